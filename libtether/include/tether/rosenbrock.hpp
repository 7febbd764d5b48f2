#pragma once
// Rosenbrock method RODAS (Hairer & Wanner, Solving Ordinary Differential Equations II,
// 2nd ed., §IV.7, Table 7.2; the coefficients of Hairer's rodas.f, the same as
// Boost.Odeint's rosenbrock4): order 4 with an embedded order 3, L-stable and stiffly
// accurate, with a continuous extension of order 3. A stiff-capable dense-output stepper with
// the interface of Odeint's dense-output steppers, for any System with a Jacobian.
//
// For x' = f(t, x), with J = ∂f/∂x and f_t = ∂f/∂t at the step's start (t, x) and
// W = I/(γh) − J, the six stages are linearly implicit, one LU of W per step:
//   W g_1 = f(t, x) + d_1 h f_t,
//   W g_s = f(t + c_s h, x + Σ_{j<s} a_sj g_j) + d_s h f_t + Σ_{j<s} c_sj g_j / h,  s = 2..6
// (c_5 = c_6 = 1, d_5 = d_6 = 0), x_new = x + Σ_{j<5} a_5j g_j + g_5 + g_6, and the
// embedded solution differs from x_new by g_6, the error estimate. Dense output on
// s = (τ − t)/h: x(τ) = (1 − s) x + s [x_new + (1 − s)(k_3 + s k_4)], with k_3, k_4 fixed
// combinations of the g's (Hairer's rodas.f, CONTRO).
//
// Error control is the project's (integrator.hpp, which instantiates this as DenseRodas, the
// stepper integrator.stepper = rodas): ErrorChecker's per-component measure on the error
// estimate g_6 and the PI step adjuster with q = 4, driven as controlled_runge_kutta drives
// it; 500 rejected trials in one step throw odeint::step_adjustment_error. f_t is a forward difference in t (one
// RHS call; exactly zero for an autonomous system). W is factorised in the system's own
// structure where it has one (HasShiftedSolver: the full model's block elimination, O(n));
// otherwise J comes from the system's jacobian(x, t), and a sparse matrix is factorised by KLU
// (sparse_lu.hpp), its symbolic analysis done once and reused while the pattern stays the same,
// a dense one by partial-pivoting LU. Where the structured solver declines (linearise or
// factorise returns false) the step uses jacobian(x, t) instead.
//
// The method needs J exact (it is not a W-method): the order conditions assume it. Where the RHS
// is not smooth (a tether segment going slack: a kink, or a jump when it snaps taut while
// stretching), the step across the switch has a large error estimate and is rejected until it
// is small; the error control, not the linearisation, carries the switch
// (tests/core/test_rosenbrock.cpp).
#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <concepts>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include <boost/numeric/odeint.hpp>

#include "tether/sparse_lu.hpp"
#include "tether/system.hpp"

namespace tether {

namespace odeint = boost::numeric::odeint;

namespace detail {

// Solves W g = b for W = I/(γh) − J, J dense or sparse, one factorisation per step.
template <class Jacobian>
class RosenbrockSolver;

template <>
class RosenbrockSolver<Matrix> {
 public:
  void factorise(const Matrix& jacobian, double diagonal) {
    w_ = -jacobian;
    w_.diagonal().array() += diagonal;
    lu_.compute(w_);
  }
  void solve(State& b) {
    solution_ = lu_.solve(b);
    b.swap(solution_);
  }

 private:
  Matrix w_;
  State solution_;
  Eigen::PartialPivLU<Matrix> lu_;
};

template <>
class RosenbrockSolver<Eigen::SparseMatrix<double>> {
 public:
  using Sparse = Eigen::SparseMatrix<double>;
  void factorise(const Sparse& jacobian, double diagonal) {
    if (!same_pattern(jacobian)) analyse(jacobian);
    // W's values: −J's in place, then the diagonal (present in W's pattern by construction).
    double* w = w_.valuePtr();
    std::fill(w, w + w_.nonZeros(), 0.0);
    const double* j = jacobian.valuePtr();
    for (Eigen::Index k = 0; k < jacobian.nonZeros(); ++k) w[slot_[k]] = -j[k];
    for (Eigen::Index i = 0; i < w_.rows(); ++i) w[diagonal_slot_[i]] += diagonal;
    if (!lu_.factorise(w_)) throw std::domain_error("Rosenbrock: I/(γh) − J is singular");
  }
  void solve(State& b) { lu_.solve(b); }

 private:
  bool same_pattern(const Sparse& j) const {
    return j.rows() == pattern_.rows() && j.nonZeros() == pattern_.nonZeros() &&
           std::equal(j.outerIndexPtr(), j.outerIndexPtr() + j.outerSize() + 1, pattern_.outerIndexPtr()) &&
           std::equal(j.innerIndexPtr(), j.innerIndexPtr() + j.nonZeros(), pattern_.innerIndexPtr());
  }
  // W's pattern is J's and the diagonal; slot_ maps each of J's entries to its place in W.
  void analyse(const Sparse& j) {
    pattern_ = j;
    pattern_.makeCompressed();
    Sparse identity(j.rows(), j.cols());
    identity.setIdentity();
    w_ = identity - pattern_;
    w_.makeCompressed();
    slot_.resize(pattern_.nonZeros());
    diagonal_slot_.resize(w_.rows());
    for (Eigen::Index c = 0; c < w_.outerSize(); ++c) {
      Sparse::InnerIterator wi(w_, c);
      for (Sparse::InnerIterator ji(pattern_, c); ji; ++ji) {
        while (wi.row() != ji.row()) ++wi;
        slot_[&ji.valueRef() - pattern_.valuePtr()] = &wi.valueRef() - w_.valuePtr();
      }
      for (Sparse::InnerIterator d(w_, c); d; ++d)
        if (d.row() == c) diagonal_slot_[c] = &d.valueRef() - w_.valuePtr();
    }
    lu_.analyse(w_);
  }

  Sparse pattern_, w_;
  std::vector<Eigen::Index> slot_, diagonal_slot_;
  SparseLu lu_;
};

// The system's own solver of W, or nothing.
struct NoShiftedSolver {};
template <class S>
struct ShiftedSolverOf {
  using type = NoShiftedSolver;
};
template <HasShiftedSolver S>
struct ShiftedSolverOf<S> {
  using type = typename S::ShiftedSolver;
};

}  // namespace detail

// A system whose jacobian(x, t) is a dense Matrix or a SparseMatrix<double>.
template <class S>
concept HasRosenbrockJacobian =
    HasJacobian<S> &&
    (std::same_as<std::remove_cvref_t<decltype(std::declval<const S&>().jacobian(State(), 0.0))>, Matrix> ||
     std::same_as<std::remove_cvref_t<decltype(std::declval<const S&>().jacobian(State(), 0.0))>,
                  Eigen::SparseMatrix<double>>);

// RODAS as a dense-output stepper over such a system, with an Odeint error checker and step
// adjuster (the interface of controlled_runge_kutta's).
template <HasRosenbrockJacobian S, class ErrorCheck, class StepAdjust>
class Rodas {
 public:
  using Jacobian = std::remove_cvref_t<decltype(std::declval<const S&>().jacobian(State(), 0.0))>;
  static constexpr int order = 4, error_order = 3;

  Rodas(const ErrorCheck& checker, const StepAdjust& adjuster) : checker_(checker), adjuster_(adjuster) {}

  void initialize(const State& x0, double t0, double dt0) {
    x_ = x0;
    t_ = t0;
    dt_ = dt0;
    x_old_ = x0;
    t_old_ = t0;
    const Eigen::Index n = x0.size();
    for (State* v : {&x_new_, &stage_, &f_, &f_t_, &work_, &k3_, &k4_}) v->resize(n);
    for (State& g : g_) g.resize(n);
  }

  // One accepted step; returns (t_old, t_new). Throws odeint::step_adjustment_error after 500
  // rejected trials and std::domain_error when W is singular. `system` is S or a wrapper that
  // forwards S's call and jacobian and gives S as model() (DenseIntegrator's call counter).
  template <class F>
  std::pair<double, double> do_step(const F& system) {
    odeint::failed_step_checker fail_checker;  // throws after 500 failed trials
    for (;;) {
      if (!adjuster_.check_step_size_limit(dt_)) dt_ = adjuster_.get_max_dt();
      const double error = attempt(system, dt_);
      if (error <= 1.0) {
        accept(dt_);
        dt_ = adjuster_.increase_step(dt_, error, order);
        return {t_old_, t_};
      }
      dt_ = adjuster_.decrease_step(dt_, std::isfinite(error) ? error : 1e10, error_order);
      ++rejected_;
      fail_checker();
    }
  }

  // One step of exactly h, accepted whatever its error (fixed-step use: order measurements).
  template <class F>
  void step_exactly(const F& system, double h) {
    attempt(system, h);
    have_jacobian_ = false;
    accept(h);
  }

  // x(t) for t in [previous_time(), current_time()], of order 3.
  void calc_state(double t, State& out) const {
    const double s = (t - t_old_) / last_dt_, s1 = 1.0 - s;
    out = s1 * x_old_ + s * (x_ + s1 * (k3_ + s * k4_));
  }

  const State& current_state() const { return x_; }
  double current_time() const { return t_; }
  const State& previous_state() const { return x_old_; }
  double previous_time() const { return t_old_; }
  double current_time_step() const { return dt_; }
  long jacobian_evaluations() const { return jacobians_; }
  long factorisations() const { return factorisations_; }  // of W: one per trial step
  long rejected_steps() const { return rejected_; }

 private:
  // Coefficients (rodas.f, METH = 1; Boost.Odeint's default_rosenbrock_coefficients).
  static constexpr double gamma = 0.25;
  static constexpr std::array<double, 4> d{0.25, -0.1043, 0.1035, 0.3620000000000023e-01};
  static constexpr std::array<double, 3> c{0.386, 0.21, 0.63};  // c_2, c_3, c_4
  static constexpr double a21 = 0.1544000000000000e+01, a31 = 0.9466785280815826e+00,
                          a32 = 0.2557011698983284e+00, a41 = 0.3314825187068521e+01,
                          a42 = 0.2896124015972201e+01, a43 = 0.9986419139977817e+00,
                          a51 = 0.1221224509226641e+01, a52 = 0.6019134481288629e+01,
                          a53 = 0.1253708332932087e+02, a54 = -0.6878860361058950e+00;
  static constexpr double c21 = -0.5668800000000000e+01, c31 = -0.2430093356833875e+01,
                          c32 = -0.2063599157091915e+00, c41 = -0.1073529058151375e+00,
                          c42 = -0.9594562251023355e+01, c43 = -0.2047028614809616e+02,
                          c51 = 0.7496443313967647e+01, c52 = -0.1024680431464352e+02,
                          c53 = -0.3399990352819905e+02, c54 = 0.1170890893206160e+02,
                          c61 = 0.8083246795921522e+01, c62 = -0.7981132988064893e+01,
                          c63 = -0.3152159432874371e+02, c64 = 0.1631930543123136e+02,
                          c65 = -0.6058818238834054e+01;
  static constexpr double d21 = 0.1012623508344586e+02, d22 = -0.7487995877610167e+01,
                          d23 = -0.3480091861555747e+02, d24 = -0.7992771707568823e+01,
                          d25 = 0.1025137723295662e+01, d31 = -0.6762803392801253e+00,
                          d32 = 0.6087714651680015e+01, d33 = 0.1643084320892478e+02,
                          d34 = 0.2476722511418386e+02, d35 = -0.6594389125716872e+01;

  // One trial step of size h from (t_, x_) into x_new_; returns the error measure (≤ 1 accepts).
  template <class F>
  double attempt(const F& system, double h) {
    auto& [g1, g2, g3, g4, g5, g6] = g_;
    if (!have_jacobian_) {  // J, f and f_t at the step's start are kept across rejections
      system(x_, f_, t_);
      const double dt = std::sqrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, std::abs(t_));
      system(x_, f_t_, t_ + dt);
      f_t_ = (f_t_ - f_) / dt;
      linearise(system);
      have_jacobian_ = true;
    }
    factorise(system, 1.0 / (gamma * h));
    ++factorisations_;
    const double inv_h = 1.0 / h;
    g1 = f_ + (d[0] * h) * f_t_;
    solve(g1);
    stage_ = x_ + a21 * g1;
    system(stage_, work_, t_ + c[0] * h);
    g2 = work_ + (d[1] * h) * f_t_ + (c21 * inv_h) * g1;
    solve(g2);
    stage_ = x_ + a31 * g1 + a32 * g2;
    system(stage_, work_, t_ + c[1] * h);
    g3 = work_ + (d[2] * h) * f_t_ + inv_h * (c31 * g1 + c32 * g2);
    solve(g3);
    stage_ = x_ + a41 * g1 + a42 * g2 + a43 * g3;
    system(stage_, work_, t_ + c[2] * h);
    g4 = work_ + (d[3] * h) * f_t_ + inv_h * (c41 * g1 + c42 * g2 + c43 * g3);
    solve(g4);
    stage_ = x_ + a51 * g1 + a52 * g2 + a53 * g3 + a54 * g4;
    system(stage_, work_, t_ + h);
    g5 = work_ + inv_h * (c51 * g1 + c52 * g2 + c53 * g3 + c54 * g4);
    solve(g5);
    stage_ += g5;
    system(stage_, work_, t_ + h);
    g6 = work_ + inv_h * (c61 * g1 + c62 * g2 + c63 * g3 + c64 * g4 + c65 * g5);
    solve(g6);
    x_new_ = stage_ + g6;
    const double error = checker_.error(algebra_, x_, f_, g6, h);
    if (error <= 1.0) have_jacobian_ = false;  // the next step starts from a new point
    return std::isfinite(error) && x_new_.allFinite() ? error : std::numeric_limits<double>::infinity();
  }

  // J at the step's start (t_, x_): in S's structure where S has a solver and it applies.
  template <class F>
  void linearise(const F& system) {
    ++jacobians_;
    if constexpr (HasShiftedSolver<S>) {
      if constexpr (std::same_as<F, S>)
        structured_ = shifted_.linearise(system, x_, t_);
      else
        structured_ = shifted_.linearise(system.model(), x_, t_);
      if (structured_) return;
    }
    jacobian_ = system.jacobian(x_, t_);
  }
  // W = I/(γh) − J, diagonal = 1/(γh). A structured factorisation that declines (a nearly
  // singular pivot) hands the rest of the step to jacobian(x, t) and the general solver; the
  // step's linearisation is counted once (work_counters.hpp).
  template <class F>
  void factorise(const F& system, double diagonal) {
    if constexpr (HasShiftedSolver<S>) {
      if (structured_ && shifted_.factorise(diagonal)) return;
      if (structured_) {
        structured_ = false;
        jacobian_ = system.jacobian(x_, t_);
      }
    }
    solver_.factorise(jacobian_, diagonal);
  }
  void solve(State& b) {
    if constexpr (HasShiftedSolver<S>)
      if (structured_) return shifted_.solve(b);
    solver_.solve(b);
  }

  void accept(double h) {
    x_old_.swap(x_);
    x_.swap(x_new_);
    t_old_ = t_;
    t_ += h;
    last_dt_ = h;
    const auto& [g1, g2, g3, g4, g5, g6] = g_;
    k3_ = d21 * g1 + d22 * g2 + d23 * g3 + d24 * g4 + d25 * g5;
    k4_ = d31 * g1 + d32 * g2 + d33 * g3 + d34 * g4 + d35 * g5;
  }

  ErrorCheck checker_;
  StepAdjust adjuster_;
  odeint::vector_space_algebra algebra_;
  detail::RosenbrockSolver<Jacobian> solver_;
  Jacobian jacobian_;
  [[no_unique_address]] typename detail::ShiftedSolverOf<S>::type shifted_;
  bool have_jacobian_ = false, structured_ = false;
  long jacobians_ = 0, factorisations_ = 0, rejected_ = 0;
  State x_, x_old_, x_new_, stage_, f_, f_t_, work_, k3_, k4_;
  std::array<State, 6> g_;
  double t_ = 0.0, t_old_ = 0.0, dt_ = 0.0, last_dt_ = 1.0;
};

}  // namespace tether
