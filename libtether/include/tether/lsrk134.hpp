#pragma once
// Niegemann, Diehl & Busch's LSRK(13,4) with an embedded 3rd-order error estimate and a cubic
// Hermite dense output, as an Odeint dense-output stepper over tether::State (the interface
// of Dop853Dense, dop853.hpp).
//
// Method: the explicit 13-stage, 4th-order Runge-Kutta method of J. Niegemann, R. Diehl and
// K. Busch, "Efficient low-storage Runge-Kutta schemes with optimized stability regions",
// J. Comput. Phys. 231 (2012) 364-372 (its 13-stage scheme of order 4; the digits as Julia's
// OrdinaryDiffEq tabulates them for its NDBLSRK134), in Williamson's 2N form: with u_0 = y_n
// and du_0 = 0, for i = 1..13
//   du_i = A_i du_{i−1} + h f(t_n + c_i h, u_{i−1}),   u_i = u_{i−1} + B_i du_i,   y_{n+1} = u_13.
// Its stability polynomial was optimised for spectra that hug the imaginary axis and bend
// into the left half-plane, as the full tether model's axial modes do (λ ≈ −(α_d/2)|λ|² + i|λ|
// up to −4 ± 12i at n = 20): there its stability bound is 0.861 s against dopri5's 0.256 s,
// 0.066 s per RHS call against 0.043 (results/BENCHMARKS.md, "LSRK(13,4)"). Where that bound,
// not accuracy, sets the step, it needs 1.5× fewer calls.
//
// Error estimate (ours; the paper gives none): e = h Σ_i d_i k_i, k_i the stage derivatives,
// with d the minimum-norm vector that satisfies the four order-3 conditions on b − d and
// d·a²c = 1/2000, a the Butcher matrix (Lsrk134Tableau below, derived at first use from A and
// B). b − d is thus a 3rd-order embedded solution whose linear error term is z⁴/2000, the size
// of dopri5's estimate (its z⁵ term: 1/1250), a scale set by accuracy on the Kepler orbit
// (results/BENCHMARKS.md); e ~ h⁴ is the error of that 3rd-order solution, and the
// 4th-order one is kept (local extrapolation), as dopri5 does with its pair. On the full
// model's damped spectrum at 0.95 of the bound |E(hλ)| <= 0.21 (dopri5's at its cap: 0.40).
// The error is measured by ErrorCheck and the step driven by StepAdjust exactly as
// Dop853Dense does (embedded_stepper.hpp), with q = 4.
//
// Dense output: the cubic Hermite interpolant of y_n, y_{n+1}, f_n and f_{n+1} (order 3, local
// error O(h⁴)), free since f_{n+1} is the next step's first stage (first same as last).
//
// Cost: 12 RHS calls per trial step (stages 2-13) and one on acceptance (f at the new point):
// 13 per accepted step. Every vector is allocated in initialize(); do_step and calc_state
// allocate nothing.
#include <Eigen/Dense>
#include <boost/numeric/odeint.hpp>

#include <array>
#include <utility>

#include "tether/embedded_stepper.hpp"
#include "tether/system.hpp"

namespace tether {

namespace lsrk134_coefficients {
// Niegemann, Diehl & Busch (2012), 16 digits (A_1 = 0). The tests check the order conditions.
inline constexpr int stages = 13;
inline constexpr std::array<double, stages> A = {
    0.0,          -0.6160178650170565, -0.4449487060774118, -1.0952033345276178, -1.2256030785959187,
    -0.2740182222332805, -0.0411952089052647, -0.1797084899153560, -1.1771530652064288, -0.4078831463120878,
    -0.8295636426191777, -4.7895970584252288, -0.6606671432964504};
inline constexpr std::array<double, stages> B = {
    0.0271990297818803, 0.1772488819905108, 0.0378528418949694, 0.6086431830142991, 0.2154313974316100,
    0.2066152563885843, 0.0415864076069797, 0.0219891884310925, 0.9893081222650993, 0.0063199019859826,
    0.3749640721105318, 1.6080235151003195, 0.0961209123818189};
// The linear error term of the embedded estimate, d·a²c (see above).
inline constexpr double estimate_scale = 1.0 / 2000.0;
}  // namespace lsrk134_coefficients

// The Butcher tableau of the 2N form and the estimate's weights, computed once. Stage i's
// argument is u_{i−1} = y_n + h Σ_j a_ij k_j with a_ij = Σ_{m=j..i−1} B_m Π_{l=j+1..m} A_l
// (0-based below), so c = a 1 and b is the same sum up to m = 13.
struct Lsrk134Tableau {
  Eigen::MatrixXd a;  // 13 × 13, strictly lower triangular
  Eigen::VectorXd b, c, d;
  static const Lsrk134Tableau& get() {
    static const Lsrk134Tableau tableau = derive();
    return tableau;
  }

 private:
  static Lsrk134Tableau derive() {
    using namespace lsrk134_coefficients;
    Lsrk134Tableau t;
    // rows.row(i) = the coefficients of h k_j in u_i (i = 0..13); du.row(i) those of du_i.
    Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(stages + 1, stages), du = Eigen::MatrixXd::Zero(stages, stages);
    for (int i = 0; i < stages; ++i) {
      if (i > 0) du.row(i) = A[i] * du.row(i - 1);
      du(i, i) = 1.0;
      rows.row(i + 1) = rows.row(i) + B[i] * du.row(i);
    }
    t.a = rows.topRows(stages);
    t.b = rows.row(stages).transpose();
    t.c = t.a.rowwise().sum();
    // Minimum-norm d with M d = r: the order-3 conditions (Σd, d·c, d·c², d·Ac all 0, so that
    // b − d keeps b's order 3) and d·a²c = estimate_scale.
    Eigen::MatrixXd M(5, stages);
    M.row(0).setOnes();
    M.row(1) = t.c.transpose();
    M.row(2) = t.c.array().square().matrix().transpose();
    M.row(3) = (t.a * t.c).transpose();
    M.row(4) = (t.a * t.a * t.c).transpose();
    Eigen::VectorXd r = Eigen::VectorXd::Zero(5);
    r[4] = estimate_scale;
    t.d = M.transpose() * (M * M.transpose()).ldlt().solve(r);
    return t;
  }
};

// The dense-output LSRK(13,4) stepper (ErrorCheck and StepAdjust: embedded_stepper.hpp).
template <class ErrorCheck, class StepAdjust>
class Lsrk134Dense : public EmbeddedStepper<ErrorCheck, StepAdjust> {
  using Base = EmbeddedStepper<ErrorCheck, StepAdjust>;
  using Base::adjuster_, Base::checker_, Base::dt_, Base::t_, Base::t_old_, Base::x_, Base::x_old_;

 public:
  static constexpr unsigned short order_value = 4;        // of the solution
  static constexpr unsigned short stepper_order_value = 4;
  static constexpr unsigned short error_order_value = 3;  // err ~ h^4: the adjuster's q − 1
  static constexpr unsigned short dense_order_value = 3;  // of the Hermite interpolant

  using Base::Base;

  // Sizes every buffer to x0 (the only allocations), and takes dt0 as the first trial step.
  void initialize(const State& x0, double t0, double dt0) {
    this->start(x0, t0, dt0);
    for (State* v : {&u_, &du_, &k_, &err_, &f_, &f_old_}) v->resize(x0.size());
  }

  // One accepted step from current_time(); returns (previous_time(), current_time()).
  template <class System>
  std::pair<double, double> do_step(System system) {
    typename boost::numeric::odeint::unwrap_reference<System>::type& sys = system;
    return this->step(sys, f_, [&] { return try_step(sys); });
  }

  // The cubic Hermite interpolant at t in [previous_time(), current_time()]:
  //   y(θ) = y_n + θ h f_n + θ² (3Δ − h (2 f_n + f_{n+1})) + θ³ (h (f_n + f_{n+1}) − 2Δ),
  // θ = (t − t_n)/h, Δ = y_{n+1} − y_n.
  void calc_state(double t, State& x) const {
    const double h = h_, s = (t - t_old_) / h;
    x = x_old_ + s * (h * f_old_ + s * ((3.0 * (x_ - x_old_) - h * (2.0 * f_old_ + f_)) +
                                        s * (h * (f_old_ + f_) - 2.0 * (x_ - x_old_))));
  }

 private:
  // One trial of the step dt_ from (t_, x_): true and the step taken, or false and dt_ cut.
  template <class System>
  bool try_step(System& sys) {
    using namespace lsrk134_coefficients;
    if (this->cut_to_limit()) return false;
    const Lsrk134Tableau& tableau = Lsrk134Tableau::get();
    const double h = dt_, t = t_;
    du_ = h * f_;
    u_ = x_ + B[0] * du_;
    err_ = tableau.d[0] * f_;
    for (int i = 1; i < stages; ++i) {
      sys(u_, k_, t + tableau.c[i] * h);
      stage_update(A[i], B[i], tableau.d[i], h);
    }
    err_ *= h;
    boost::numeric::odeint::vector_space_algebra algebra;
    const double err = checker_.error(algebra, x_, f_, err_, h);
    if (this->rejected(h, err, error_order_value)) return false;
    // Accepted: the new point and its derivative, the next step's first stage.
    x_old_.swap(x_);
    x_.swap(u_);
    f_old_.swap(f_);
    t_old_ = t;
    t_ = t + h;
    h_ = h;  // not t_ − t_old_, which differs from h in the last bit
    sys(x_, f_, t_);
    dt_ = adjuster_.increase_step(h, err, stepper_order_value);
    return true;
  }

  // One pass over the registers instead of three Eigen statements (results/BENCHMARKS.md, "The
  // tolerance of the chaotic points"). __restrict holds: the four are distinct members, each
  // with its own buffer, and the swaps in try_step never make two of them share one.
  void stage_update(double a, double b, double d, double h) {
    double* __restrict du = du_.data();
    double* __restrict u = u_.data();
    double* __restrict err = err_.data();
    const double* __restrict k = k_.data();
    for (Eigen::Index j = 0, n = u_.size(); j < n; ++j) {
      du[j] = a * du[j] + h * k[j];
      u[j] += b * du[j];
      err[j] += d * k[j];
    }
  }

  State u_, du_, k_;  // the 2N registers and a stage's derivative
  State err_;         // the error estimate
  State f_, f_old_;   // f(t_, x_) (once Base's derivative is ready) and f(t_old_, x_old_)
  double h_ = 0.0;    // the last accepted step
};

}  // namespace tether
