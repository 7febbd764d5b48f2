#pragma once
// Integration driver over any tether::System: adaptive Dormand-Prince 5(4) with dense output
// (the default) or Runge-Kutta-Fehlberg 7(8), both from Boost.Odeint, or Dormand-Prince
// 8(5,3) with its 7th-order dense output (dop853.hpp); Niegemann-Diehl-Busch LSRK(13,4), whose
// stability region suits the full model's axial modes, with a Hermite dense output
// (lsrk134.hpp); and, for a system with a Jacobian, the L-stable Rosenbrock method RODAS with
// dense output (rosenbrock.hpp), for stiff problems.
//
// Error control is Odeint's per component, |err_i| <= atol + rtol (|x_i| + |dt| |dx_i/dt|),
// computed by ErrorChecker below, for every stepper; a tangent flow's columns take atol
// scaled by their norm (IntegratorSettings::tangent_offset). On a system with stiff damped
// modes (HasReferenceSpectrum: the full model) an explicit stepper's step is capped at 0.95 of
// its stability bound on them (stability_limited), unless IntegratorSettings::stability_limit
// is off.
// Every integration counts its work (work_counters.hpp): DenseIntegrator::counters() and
// integrate_observed's `work` argument.
// A step failure, a non-finite state or an exhausted step budget (max_steps attempted steps
// in one integration: a failure, never a hang) raises IntegrationError naming the time and
// the cause.
#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include "tether/dop853.hpp"
#include "tether/lsrk134.hpp"
#include "tether/rosenbrock.hpp"
#include "tether/system.hpp"
#include "tether/work_counters.hpp"

namespace tether {

enum class StepperKind { dopri5, dop853, lsrk134, rkf78, rodas };

// The case key's word for a stepper (integrator.stepper).
inline const char* to_string(StepperKind k) {
  switch (k) {
    case StepperKind::dopri5: return "dopri5";
    case StepperKind::dop853: return "dop853";
    case StepperKind::lsrk134: return "lsrk134";
    case StepperKind::rkf78: return "rkf78";
    case StepperKind::rodas: return "rodas";
  }
  return "?";
}

struct IntegratorSettings {
  double rtol = 1e-10;         // relative tolerance [-]
  double atol = 1e-10;         // absolute tolerance [state units]
  double max_step = 0.0;       // largest step [s]; 0 means unbounded
  double initial_step = 1e-2;  // first trial step [s]
  StepperKind stepper = StepperKind::dopri5;
  long max_steps = 100000000;  // step budget of one integration (from initialize() on)
  // An explicit stepper on a system with a reference spectrum (HasReferenceSpectrum: the full
  // model) takes max_step = min(max_step, stability_margin × its stability bound on that
  // spectrum): stability_limited below.
  bool stability_limit = true;
  // With stepper lsrk134 (the others ignore it): hand the steps to dopri5 while lsrk134's
  // step is below dopri5's stability cap, and back (DenseIntegrator, "Handover").
  bool handover = false;
  // The tangent block of a variational flow's state (set by analysis/tangent.hpp's
  // tangent_settings): from index tangent_offset = n on, the tangent_count columns of Q
  // (n × k, column-major), or Qᵀ (k × n) when tangent_transposed. Q' = J Q is linear, so a
  // column's error is measured against the column's own size: per component
  // atol ‖Q_c‖₂ + rtol (|Q_ic| + h |Q'_ic|), with ‖Q_c‖₂ at the step's start (ErrorChecker).
  // The components after the block (the chaos indicators' MEGNO integrals), and a block that
  // does not fit in the state, are measured per component as the trajectory is.
  // tangent_tolerance > 0 replaces atol and rtol for every component from tangent_offset on.
  // Every integration that is not of a tangent flow leaves these at 0.
  double tangent_tolerance = 0.0;
  Eigen::Index tangent_offset = 0;
  Eigen::Index tangent_count = 0;
  bool tangent_transposed = false;
};

class IntegrationError : public std::runtime_error {
 public:
  IntegrationError(double t, const std::string& cause)
      : std::runtime_error("integration stopped at t = " + time_text(t) + " s: " + cause), time_(t) {}
  double time() const { return time_; }

 private:
  // Ten significant digits ("12243.79105", "3.2e-05"): std::to_string would print "0.000032".
  static std::string time_text(double t) {
    char text[32];
    std::snprintf(text, sizeof text, "%.10g", t);
    return text;
  }
  double time_;
};

inline IntegrationError step_budget_exhausted(double t, long max_steps) {
  return IntegrationError(t, "step budget exhausted: " + std::to_string(max_steps) +
                                 " steps taken (integrator.max_steps); the step size has shrunk or max_step is tiny");
}

// The cause of a failed step-size control, as DenseIntegrator reports it (Odeint's text inside).
inline std::string step_control_failed(const std::string& odeint_text) {
  return "step size control failed (" + odeint_text + ")";
}
// Odeint's text for `trials` failed trials of one step (its failed_step_checker's own).
inline std::string trial_limit_text(int trials) {
  boost::numeric::odeint::failed_step_checker checker(trials);
  try {
    for (int i = 0; i <= trials; ++i) checker();
  } catch (const boost::numeric::odeint::step_adjustment_error& e) {
    return e.what();
  }
  return "";
}

// Steps that move x but not t, in a row, after which an integration fails (DenseIntegrator::step).
inline constexpr long max_stalled_steps = 1000;
inline IntegrationError step_stalled(double t, double step) {
  char text[256];
  std::snprintf(text, sizeof text,
                "the step size stayed below the spacing of doubles at t for %ld steps (%.3g s): the error "
                "control cannot pass a discontinuity at this tolerance (integrator.rtol, atol, "
                "tangent_tolerance)",
                max_stalled_steps, step);
  return IntegrationError(t, text);
}

// x.allFinite(), checked after every step. Eigen's allFinite is a scalar loop with an early
// exit (8% of the 132-exponent spectrum's instructions at 17 556 components, 4% of its time);
// a sum is vectorised, and it is finite only if every component is, since a NaN or an
// infinity carries through it. Only a sum that overflows leaves the answer to allFinite.
inline bool all_finite(const State& x) { return std::isfinite(x.sum()) || x.allFinite(); }

namespace odeint = boost::numeric::odeint;
using Dopri5 = odeint::runge_kutta_dopri5<State, double, State, double, odeint::vector_space_algebra>;
using Rkf78 = odeint::runge_kutta_fehlberg78<State, double, State, double, odeint::vector_space_algebra>;

inline double max_step_or_inf(const IntegratorSettings& s) {
  return s.max_step > 0.0 ? s.max_step : std::numeric_limits<double>::max();
}

// Odeint's default error check, max_i |err_i| / (atol + rtol (|x_i| + |dt| |dx_i/dt|)), with
// the same operations in the same order (hence the same bits) on Eigen arrays. Odeint's
// generic version copies three state vectors per step (its get_unit_value returns by value):
// three heap allocations per step, 10% of a reduced-model sweep. A tangent flow's block
// (IntegratorSettings::tangent_offset) is measured column by column, with atol scaled by the
// column's norm, so that the test does not change when a column is scaled: the columns
// grow like e^(λ t) between renormalisations (to 1e9 at e = 0.3625), and against a fixed atol
// the components of a grown column that pass near 0 asked for steps below the spacing of
// doubles at t where J jumps (README, "Switches: saltation").
class ErrorChecker {
 public:
  using value_type = double;
  using algebra_type = odeint::vector_space_algebra;
  using operations_type = odeint::default_operations;

  ErrorChecker(double atol, double rtol) : atol_(atol), rtol_(rtol) {}
  explicit ErrorChecker(const IntegratorSettings& s) : atol_(s.atol), rtol_(s.rtol) {
    if (s.tangent_offset > 0) {
      split_ = s.tangent_offset;
      count_ = s.tangent_count;
      transposed_ = s.tangent_transposed;
      const bool own = s.tangent_tolerance > 0.0;
      tangent_atol_ = own ? s.tangent_tolerance : s.atol;
      tangent_rtol_ = own ? s.tangent_tolerance : s.rtol;
    }
  }
  template <class Algebra>
  double error(Algebra&, const State& x_old, const State& dxdt_old, const State& x_err, double dt) const {
    const double abs_dt = std::abs(dt);
    const Eigen::Index size = x_err.size(), head = std::min(split_, size);
    const Eigen::Index block = count_ * split_ <= size - head ? count_ * split_ : 0, tail = size - head - block;
    double e = measure(x_old.head(head), dxdt_old.head(head), x_err.head(head), abs_dt, atol_, rtol_);
    if (block > 0) {
      e = std::max(e, measure_columns(x_old.data() + head, dxdt_old.data() + head, x_err.data() + head, abs_dt));
    }
    if (tail > 0) {
      e = std::max(e, measure(x_old.tail(tail), dxdt_old.tail(tail), x_err.tail(tail), abs_dt, tangent_atol_,
                              tangent_rtol_));
    }
    return e;
  }

 private:
  template <class V>
  static double measure(const V& x_old, const V& dxdt_old, const V& x_err, double abs_dt, double atol, double rtol) {
    return (x_err.array().abs() / (atol + rtol * (x_old.array().abs() + abs_dt * dxdt_old.array().abs())))
        .maxCoeff();
  }
  // The loops follow the storage: Q's columns are contiguous (n × k, and Qᵀ for k = 1), or,
  // transposed (k × n), each state component's k values are. For k = 2 or 4 the transposed
  // block is read as rows of 4 (component i in column i mod k): 208 ns per call for
  // n = 132, k = 2, against 357-600 ns written as Eigen row-wise expressions (AMD EPYC, a
  // harness; 110 ns with a fixed atol). ‖Q_c‖ is the plain 2-norm: tangent columns are
  // renormalised long before its square could overflow. A zero column (its error is zero
  // too) is measured against atol.
  double measure_columns(const double* x, const double* dxdt, const double* err, double abs_dt) const {
    using Flat = Eigen::Map<const Eigen::ArrayXd>;
    const Eigen::Index n = split_, k = count_, size = n * k;
    double worst = 0.0;
    if (!transposed_ || k == 1) {
      for (Eigen::Index c = 0; c < k; ++c) {
        const Flat q(x + c * n, n), dq(dxdt + c * n, n), e(err + c * n, n);
        worst = std::max(worst, measure(q, dq, e, abs_dt, column_atol(q.matrix().squaredNorm()), tangent_rtol_));
      }
      return worst;
    }
    if (4 % k == 0) {
      const Eigen::Index body = size / 4 * 4;
      const auto quad = [](const double* p) { return Eigen::Array4d::Map(p); };
      Eigen::Array4d sums = Eigen::Array4d::Zero();
      for (Eigen::Index i = 0; i < body; i += 4) sums += quad(x + i).square();
      std::array<double, 4> squares{};
      for (int r = 0; r < 4; ++r) squares[r % k] += sums[r];
      for (Eigen::Index i = body; i < size; ++i) squares[i % k] += x[i] * x[i];
      Eigen::Array4d atol;
      for (int r = 0; r < 4; ++r) atol[r] = column_atol(squares[r % k]);
      Eigen::Array4d ratio = Eigen::Array4d::Zero();
      for (Eigen::Index i = 0; i < body; i += 4) {
        ratio = ratio.max(quad(err + i).abs() /
                          (atol + tangent_rtol_ * (quad(x + i).abs() + abs_dt * quad(dxdt + i).abs())));
      }
      worst = ratio.maxCoeff();
      for (Eigen::Index i = body; i < size; ++i) {
        worst = std::max(worst, measure(Flat(x + i, 1), Flat(dxdt + i, 1), Flat(err + i, 1), abs_dt, atol[i % 4],
                                        tangent_rtol_));
      }
      return worst;
    }
    using Block = Eigen::Map<const Eigen::ArrayXXd>;
    const Block q(x, k, n), dq(dxdt, k, n), e(err, k, n);
    atol_scratch_ = q.square().rowwise().sum();
    for (Eigen::Index c = 0; c < k; ++c) atol_scratch_[c] = column_atol(atol_scratch_[c]);
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto ratio = e.col(i).abs() / (atol_scratch_ + tangent_rtol_ * (q.col(i).abs() + abs_dt * dq.col(i).abs()));
      worst = std::max(worst, ratio.maxCoeff());
    }
    return worst;
  }
  double column_atol(double squared_norm) const {
    return tangent_atol_ * (squared_norm > 0.0 ? std::sqrt(squared_norm) : 1.0);
  }
  double atol_, rtol_;
  Eigen::Index split_ = std::numeric_limits<Eigen::Index>::max();
  Eigen::Index count_ = 0;
  bool transposed_ = false;
  double tangent_atol_ = 0.0, tangent_rtol_ = 0.0;
  mutable Eigen::ArrayXd atol_scratch_;  // atol ‖Q_c‖₂ per column, for k > 4
};

// Step-size control: Gustafsson's PI controller (Gustafsson, ACM TOMS 17, 1991; Hairer &
// Wanner, Solving ODEs II, §IV.2), in place of Odeint's I-controller. With err the error
// measure above (a step is accepted when err <= 1) and q the method's order:
//   accepted:  h ← h · clamp((ρ/err)^(k_I/q) · (err_prev/err)^(k_P/q), 0.2, 5),
//              and no growth right after a rejection;
//   rejected:  h ← h · max(0.9 err^(−1/q), 0.2)   (Hairer's cut; Odeint's is err^(−1/(q−2))).
// k_I = 0.3, k_P = 0.4 and ρ = 0.8 are Gustafsson's values: at a steady error the step
// settles at err = ρ. The err_prev/err term damps the accept/reject cycle of a step limited by
// stability rather than accuracy (the full model's stiff axial modes), where the I-controller
// rejects one step in four (results/BENCHMARKS.md).
class PiStepAdjuster {
 public:
  using time_type = double;
  using value_type = double;
  static constexpr double integral_gain = 0.3, proportional_gain = 0.4, target = 0.8;  // k_I, k_P, ρ

  explicit PiStepAdjuster(double max_dt) : max_dt_(max_dt) {}

  // Odeint passes the embedded error order, q − 1, here and q to increase_step.
  double decrease_step(double dt, double error, int error_order) {
    rejected_ = true;
    return limit(dt * std::max(0.9 * std::pow(error, -1.0 / (error_order + 1)), 0.2));
  }
  double increase_step(double dt, double error, int stepper_order) {
    const double err = std::max(error, 1e-10);  // a zero error would ask for an infinite step
    const double q = stepper_order;
    double factor = std::clamp(std::pow(target / err, integral_gain / q) *
                                   std::pow(previous_error_ / err, proportional_gain / q), 0.2, 5.0);
    if (rejected_) factor = std::min(factor, 1.0);
    previous_error_ = err;
    rejected_ = false;
    return limit(dt * factor);
  }
  // Odeint replaces a too-large trial step by get_max_dt(): keep the direction of the step.
  bool check_step_size_limit(double dt) {
    direction_ = dt < 0.0 ? -1.0 : 1.0;
    return std::abs(dt) <= max_dt_;
  }
  double get_max_dt() const { return direction_ * max_dt_; }

 private:
  double limit(double dt) const { return std::abs(dt) <= max_dt_ ? dt : std::copysign(max_dt_, dt); }

  double max_dt_;
  double previous_error_ = target;
  bool rejected_ = false;
  double direction_ = 1.0;  // sign of the last trial step
};

template <class Stepper>
using Controlled = odeint::controlled_runge_kutta<Stepper, ErrorChecker, PiStepAdjuster>;

template <class Stepper>
Controlled<Stepper> make_controlled(const IntegratorSettings& s) {
  return Controlled<Stepper>(ErrorChecker(s), PiStepAdjuster(max_step_or_inf(s)));
}

// The dense-output steppers. Each is an Odeint dense-output stepper (initialize, do_step,
// calc_state, current_state, previous_state, current_time, previous_time) with the
// StepperKind that selects it and a factory from the settings, so that DenseIntegrator can
// choose one at run time.
class DenseDopri5 {
 public:
  static constexpr StepperKind kind = StepperKind::dopri5;
  static DenseDopri5 make(const IntegratorSettings& s) { return DenseDopri5(make_controlled<Dopri5>(s), max_step_or_inf(s)); }

  // Odeint's dense_output_runge_kutta<Controlled<Dopri5>, explicit_controlled_stepper_fsal_tag>,
  // the same calls in the same order (hence the same bits), which also counts its rejected
  // trial steps: Odeint's keeps its controller, and so that count, to itself. max_dt is the
  // controller's: a trial beyond it is cut before any stage, which is no rejection.
  DenseDopri5(const Controlled<Dopri5>& stepper, double max_dt) : stepper_(stepper), max_dt_(max_dt) {}

  void initialize(const State& x0, double t0, double dt0) {
    x_[0] = x0;
    for (State* v : {&x_[1], &dxdt_[0], &dxdt_[1]}) v->resize(x0.size());
    current_ = 0;
    t_ = t_old_ = t0;
    dt_ = dt0;
    derivative_ready_ = false;
  }
  template <class System>
  std::pair<double, double> do_step(System system) {
    if (!derivative_ready_) {
      typename odeint::unwrap_reference<System>::type& sys = system;
      sys(x_[current_], dxdt_[current_], t_);
      derivative_ready_ = true;
    }
    odeint::failed_step_checker fail_checker;  // throws after 500 trials, as Odeint's
    t_old_ = t_;
    for (;;) {
      const bool cut = !(std::abs(dt_) <= max_dt_);  // the controller's check_step_size_limit
      const odeint::controlled_step_result result =
          stepper_.try_step(system, x_[current_], dxdt_[current_], t_, x_[1 - current_], dxdt_[1 - current_], dt_);
      fail_checker();
      if (result == odeint::success) break;
      if (!cut) ++rejected_;
    }
    current_ = 1 - current_;
    return {t_old_, t_};
  }
  void calc_state(double t, State& x) const {
    stepper_.stepper().calc_state(t, x, x_[1 - current_], dxdt_[1 - current_], t_old_, x_[current_], dxdt_[current_], t_);
  }
  const State& current_state() const { return x_[current_]; }
  const State& previous_state() const { return x_[1 - current_]; }
  double current_time() const { return t_; }
  double previous_time() const { return t_old_; }
  double current_time_step() const { return dt_; }
  long rejected_steps() const { return rejected_; }

 private:
  Controlled<Dopri5> stepper_;
  double max_dt_;
  std::array<State, 2> x_, dxdt_;  // x_[current_] is the current state, the other the previous one
  int current_ = 0;
  double t_ = 0.0, t_old_ = 0.0, dt_ = 0.0;
  bool derivative_ready_ = false;
  long rejected_ = 0;
};

struct DenseDop853 : Dop853Dense<ErrorChecker, PiStepAdjuster> {
  using Dop853Dense::Dop853Dense;
  static constexpr StepperKind kind = StepperKind::dop853;
  static DenseDop853 make(const IntegratorSettings& s) {
    return DenseDop853(ErrorChecker(s), PiStepAdjuster(max_step_or_inf(s)));
  }
};

struct DenseLsrk134 : Lsrk134Dense<ErrorChecker, PiStepAdjuster> {
  using Lsrk134Dense::Lsrk134Dense;
  static constexpr StepperKind kind = StepperKind::lsrk134;
  static DenseLsrk134 make(const IntegratorSettings& s) {
    return DenseLsrk134(ErrorChecker(s), PiStepAdjuster(max_step_or_inf(s)));
  }
};

template <HasRosenbrockJacobian S>
struct DenseRodas : Rodas<S, ErrorChecker, PiStepAdjuster> {
  using Rodas<S, ErrorChecker, PiStepAdjuster>::Rodas;
  static constexpr StepperKind kind = StepperKind::rodas;
  static DenseRodas make(const IntegratorSettings& s) {
    return DenseRodas(ErrorChecker(s), PiStepAdjuster(max_step_or_inf(s)));
  }
};

// The stability bound of an explicit stepper on a linear spectrum. A step h maps y' = λy to
// y_{n+1} = R(hλ) y_n, R the method's stability polynomial, so a mode with Re λ < 0 decays
// only while |R(hλ)| <= 1. Beyond the first h along hλ's ray where |R| exceeds 1 the error
// control finds the bound by trial and error instead: on the full model's stiffest axial mode
// (λ ≈ −4 ± 12i at n = 20, bound 0.256 s for dopri5) it rejected one trial per four accepted
// steps (results/BENCHMARKS.md, "The stability limit").
//
// R is measured on the stepper itself, not copied from its tableau: one step h = 1 of the
// real form of y' = zy, y' = [[a, −b], [b, a]] y with z = a + ib, from (1, 0) gives
// (Re R(z), Im R(z)). Sixteen such steps on |z| = 4 and a discrete Fourier transform give
// R's coefficients exactly up to rounding, R's degree being at most the number of stages
// (dopri5 7, dop853 12, lsrk134 13, rkf78 13) and so below 16.
namespace detail {

struct TestEquation {  // y' = zy in real form
  double a, b;
  void operator()(const State& y, State& dydt, double) const {
    dydt.resize(2);
    dydt << a * y[0] - b * y[1], b * y[0] + a * y[1];
  }
  Eigen::Index dimension() const { return 2; }
};

inline std::complex<double> one_step_amplification(StepperKind kind, std::complex<double> z) {
  const TestEquation system{z.real(), z.imag()};
  State y(2);
  y << 1.0, 0.0;
  if (kind == StepperKind::dopri5) Dopri5().do_step(system, y, 0.0, 1.0);
  if (kind == StepperKind::rkf78) Rkf78().do_step(system, y, 0.0, 1.0);
  const auto fixed_step = [&](auto stepper) {  // one step: no error test can fail, max_step = 1
    stepper.initialize(y, 0.0, 1.0);
    stepper.do_step(system);
    y = stepper.current_state();
  };
  if (kind == StepperKind::dop853) fixed_step(DenseDop853(ErrorChecker(1e300, 0.0), PiStepAdjuster(1.0)));
  if (kind == StepperKind::lsrk134) fixed_step(DenseLsrk134(ErrorChecker(1e300, 0.0), PiStepAdjuster(1.0)));
  return {y[0], y[1]};
}

}  // namespace detail

// R's coefficients, R(z) = Σ_k c_k z^k, of an explicit stepper (measured once per stepper).
using StabilityPolynomial = std::array<double, 16>;
inline StabilityPolynomial measure_stability_polynomial(StepperKind kind) {
  constexpr int points = 16;
  constexpr double radius = 4.0;
  std::array<std::complex<double>, points> r;
  for (int j = 0; j < points; ++j)
    r[j] = detail::one_step_amplification(kind, std::polar(radius, 2.0 * std::numbers::pi * j / points));
  StabilityPolynomial c{};
  for (int k = 0; k < points; ++k) {
    std::complex<double> sum = 0.0;
    for (int j = 0; j < points; ++j) sum += r[j] * std::polar(1.0, -2.0 * std::numbers::pi * j * k / points);
    c[k] = sum.real() / points / std::pow(radius, k);
  }
  return c;
}
inline const StabilityPolynomial& stability_polynomial(StepperKind kind) {
  static const std::array<StabilityPolynomial, 4> measured = {
      measure_stability_polynomial(StepperKind::dopri5), measure_stability_polynomial(StepperKind::dop853),
      measure_stability_polynomial(StepperKind::lsrk134), measure_stability_polynomial(StepperKind::rkf78)};
  if (kind == StepperKind::rodas) throw std::invalid_argument("rodas is implicit: it has no stability polynomial");
  static_assert(static_cast<int>(StepperKind::dopri5) == 0 && static_cast<int>(StepperKind::dop853) == 1 &&
                static_cast<int>(StepperKind::lsrk134) == 2 && static_cast<int>(StepperKind::rkf78) == 3);
  return measured[static_cast<std::size_t>(kind)];
}

// The largest h for which every damped mode of `spectrum` has |R(sλ)| <= 1 for all
// 0 < s <= h: along each ray, the first |z| where |R| exceeds 1, scanned in steps of 0.02 up
// to 16 and refined by bisection, divided by |λ|. A mode counts as damped when
// Re λ < −1e-8 |λ|: an eigensolver returns an undamped mode's zero real part as ±1e-16 |λ|,
// and dopri5 (unstable on the imaginary axis beyond 0.997) would then bound the step by it or
// not, by rounding. Undamped and growing modes are motion the error control follows, not a
// bound. Infinite for rodas (L-stable) and for a spectrum without damped modes.
inline double stability_step_limit(StepperKind kind, const Eigen::VectorXcd& spectrum) {
  double limit = std::numeric_limits<double>::infinity();
  if (kind == StepperKind::rodas) return limit;
  const StabilityPolynomial& c = stability_polynomial(kind);
  const auto amplification = [&c](std::complex<double> z) {
    std::complex<double> r = 0.0;
    for (auto k = c.rbegin(); k != c.rend(); ++k) r = r * z + *k;
    return std::abs(r);
  };
  constexpr double scan = 0.02, reach = 16.0;
  for (const std::complex<double> lambda : spectrum) {
    if (!(lambda.real() < -1e-8 * std::abs(lambda))) continue;
    const std::complex<double> ray = lambda / std::abs(lambda);
    double inside = 0.0, outside = 0.0;
    for (double s = scan; s <= reach && outside == 0.0; s += scan) (amplification(s * ray) > 1.0 ? outside : inside) = s;
    if (outside == 0.0) continue;
    for (int i = 0; i < 50; ++i) {
      const double mid = 0.5 * (inside + outside);
      (amplification(mid * ray) > 1.0 ? outside : inside) = mid;
    }
    limit = std::min(limit, inside / std::abs(lambda));
  }
  return limit;
}

// The fraction of the bound a step is capped at. At the bound itself a stiff mode is not
// damped at all (|R| = 1); at 0.95 of it the full model's axial mode above has |R| = 0.74 a
// step, a decay of 1.3 /s against its physical 4 /s, for 5% more steps.
inline constexpr double stability_margin = 0.95;

// The settings an integration of `system` runs with: max_step capped at stability_margin ×
// stability_step_limit on the system's reference spectrum, for an explicit stepper, unless
// settings.stability_limit is off or the system declares no spectrum.
template <System S>
IntegratorSettings stability_limited(const S& system, IntegratorSettings settings) {
  if constexpr (HasReferenceSpectrum<S>) {
    if (settings.stability_limit && settings.stepper != StepperKind::rodas) {
      const double limit = stability_margin * stability_step_limit(settings.stepper, system.reference_spectrum());
      if (limit > 0.0 && limit < max_step_or_inf(settings)) settings.max_step = limit;  // 0 would mean unbounded
    }
  }
  return settings;
}

// The dense steppers DenseIntegrator<S> can run: adding one is adding it to this list. RODAS
// needs the system's Jacobian, so it is listed for the systems that have one.
template <System S>
struct DenseStepperList {
  using type = std::variant<DenseDopri5, DenseDop853, DenseLsrk134>;
};
template <HasRosenbrockJacobian S>
struct DenseStepperList<S> {
  using type = std::variant<DenseDopri5, DenseDop853, DenseLsrk134, DenseRodas<S>>;
};
template <System S>
using DenseSteppers = typename DenseStepperList<S>::type;

namespace detail {

template <class Variant, std::size_t I = 0>
bool has_alternative(StepperKind kind) {
  if constexpr (I == std::variant_size_v<Variant>) {
    return false;
  } else {
    return std::variant_alternative_t<I, Variant>::kind == kind || has_alternative<Variant, I + 1>(kind);
  }
}

template <class Variant, std::size_t I = 0>
std::string alternative_names() {
  if constexpr (I == std::variant_size_v<Variant>) {
    return "";
  } else {
    const std::string rest = alternative_names<Variant, I + 1>();
    return to_string(std::variant_alternative_t<I, Variant>::kind) + (rest.empty() ? "" : " | " + rest);
  }
}

template <class Variant, std::size_t I = 0>
Variant make_alternative(const IntegratorSettings& s) {
  if constexpr (I == std::variant_size_v<Variant>) {
    throw std::invalid_argument(std::string("integrator.stepper = ") + to_string(s.stepper) +
                                (s.stepper == StepperKind::rodas ? " needs the system's Jacobian, which this one lacks"
                                                                 : " has no dense output") +
                                ": expected one of " + alternative_names<Variant>());
  } else {
    using T = std::variant_alternative_t<I, Variant>;
    if (T::kind == s.stepper) return Variant(std::in_place_index<I>, T::make(s));
    return make_alternative<Variant, I + 1>(s);
  }
}

}  // namespace detail

// Whether DenseIntegrator<S> runs `kind`, and the words of those it runs ("dopri5 | dop853 | lsrk134",
// and "| rodas" for a system with a Jacobian).
template <System S>
bool has_dense_output(StepperKind kind) {
  return detail::has_alternative<DenseSteppers<S>>(kind);
}
template <System S>
std::string dense_stepper_names() {
  return detail::alternative_names<DenseSteppers<S>>();
}

// The system as the steppers see it: every call counted, through a pointer to the counter of
// the integrator that owns the system (the system itself is a const value, copied freely).
// One increment per call; the call itself is forwarded, and inlined as before.
template <System S>
struct CountingSystem {
  const S* system;
  std::int64_t* calls;
  void operator()(const State& x, State& dxdt, double t) const {
    ++*calls;
    (*system)(x, dxdt, t);
  }
  Eigen::Index dimension() const { return system->dimension(); }
  const S& model() const { return *system; }  // for S's own solvers (rosenbrock.hpp)
  decltype(auto) jacobian(const State& x, double t) const
    requires HasJacobian<S>
  {
    return system->jacobian(x, t);
  }
};

// Adaptive stepping with dense output: the building block of observers and events. The
// stepper is settings.stepper, one of DenseSteppers<S> (std::invalid_argument otherwise,
// e.g. for rkf78, which has no dense output); each call is one std::visit, no allocation.
// counters() is the work since construction, over every initialize().
//
// State jumps (HasStateJumps: the tangent flow of a system with switches). After each step
// the switches' sides are compared with the step's start; if one changed, the change is
// bracketed by bisection on the dense output to adjacent doubles (lo, hi], and the step ends
// at hi: current_time() and current_state() are hi and the state there, before the jump,
// and state_at stays valid up to hi. The next step() continues from
// jump(state(lo), lo, state(hi), hi), as does a restart() within (lo, hi]; initialize()
// drops the jump, and a state read at hi with state_at is the one before it. A switch that
// changes side twice within one step is not seen; the step-size control keeps steps short
// next to the switches of the tether model (its RHS kinks or jumps there). A system that
// slides along a switch (the field pointing into it from both sides) would be cut at every
// step; the tether model's switches are crossed, not slid along.
//
// Handover (settings.handover, with stepper lsrk134; other steppers have no lsrk134 steps to
// hand over and run as without it). LSRK(13,4) pays 13 RHS calls a step for a
// stability bound 3.4× dopri5's (6 calls a step, first same as last): it wins where stability
// holds the step, and loses about 2× where accuracy holds it below dopri5's own cap (the
// full model's slack episodes and fast tumbling: results/BENCHMARKS.md, "Handover between
// lsrk134 and dopri5"). Before each step, lsrk134 whose next step is below dopri5's cap (its
// max_step from stability_limited) gives way to dopri5 at that step; dopri5 whose step has sat
// at its cap for handover_capped_steps accepted steps in a row gives way to lsrk134, at the
// step where the two cost the same calls per second, 13/6 of that cap. Between the cap and
// 13/6 of it lsrk134 keeps the run: handing over there as well was measured no cheaper.
// Where lsrk134 cannot reach 13/6 of dopri5's cap (its own max_step is lower: a user's
// max_step), or dopri5 has no cap (no reference spectrum, as the reduced model, or
// stability_limit off), the run is dopri5's from its second step on. Each handover starts the
// new stepper afresh (one RHS call, an empty controller memory) within the same step budget;
// initialize() starts with lsrk134, restart() and a state jump go on with the stepper in use.
inline constexpr int handover_capped_steps = 3;
inline constexpr double handover_break_even = 13.0 / 6.0;  // lsrk134's calls a step over dopri5's

template <System S>
class DenseIntegrator {
 public:
  DenseIntegrator(const S& system, const IntegratorSettings& settings)
      : system_(system),
        settings_(stability_limited(system, settings)),
        handover_(settings.handover && settings.stepper == StepperKind::lsrk134),
        dopri5_(handover_ ? handover_partner(system, settings) : IntegratorSettings{}),
        lsrk134_pays_(dopri5_.max_step > 0.0 && max_step_or_inf(settings_) >= handover_break_even * dopri5_.max_step),
        stepper_(detail::make_alternative<Steppers>(settings_)) {}

  // Starts afresh from (x, t): a new controller too, so that a restart steps exactly as a
  // new integrator would, whatever the step-size memory of the run before. A pending state
  // jump is dropped.
  void initialize(const State& x, double t) { start(x, t, settings_.initial_step); }

  // Continues from (x, t), a state changed between steps (renormalised tangent vectors): as
  // initialize, but the first trial step is the one the controller last chose, and the
  // stepper the one in use, so that a run restarted every block does not climb back up from
  // settings.initial_step each time. A restart within the bracket of a pending jump, (lo, hi],
  // applies the jump to x.
  void restart(const State& x, double t) {
    if constexpr (HasStateJumps<S>) {
      if (jump_pending_ && t > before_time_) {
        start(jumped(x), t, last_step(), running());
        return;
      }
    }
    start(x, t, last_step(), running());
  }

  // The steppers keep pointers to system_ and the counters (DOP853's dense output calls the
  // system from state_at), so an integrator stays where it was built.
  DenseIntegrator(const DenseIntegrator&) = delete;
  DenseIntegrator& operator=(const DenseIntegrator&) = delete;

  // One accepted adaptive step. Throws IntegrationError on failure or a non-finite state.
  void step() {
    if constexpr (HasStateJumps<S>) continue_after_jump();
    if (handover_ && steps_ > 0 && !jump_pending_) hand_over();
    if (++steps_ > settings_.max_steps) throw step_budget_exhausted(current_time(), settings_.max_steps);
    as_integration_error([&] {
      std::tie(previous_time_, current_time_) =
          std::visit([&](auto& st) { return st.do_step(CountingSystem<S>{&system_, &rhs_calls_}); }, stepper_);
    });
    ++accepted_steps_;
    // A step below the spacing of doubles at t moves x but not t. The controller grows the
    // step by at most 5× per accepted step, so one that can recover is above the spacing again
    // within log_5(spacing/h) < 440 steps even from h = 1e-300; one that cannot (seen at a kink
    // of the tangent flow whose vectors had grown to 1e9 against a fixed atol = 1e-10, before
    // the columns' atol was scaled by their norm: the step alternated between 1e-14 and
    // 5e-14 s) would spend the whole step budget there.
    if (current_time_ != previous_time_) {
      stalled_steps_ = 0;
    } else if (++stalled_steps_ >= max_stalled_steps) {
      throw step_stalled(current_time_, last_step());
    }
    if constexpr (HasStateJumps<S>) end_at_switch();
    if (!all_finite(current_state())) {
      throw IntegrationError(current_time(), "state became non-finite (NaN or Inf)");
    }
    if constexpr (HasStateCheck<S>) {
      const std::string problem = system_.check_state(current_state(), current_time());
      if (!problem.empty()) throw IntegrationError(current_time(), problem);
    }
  }

  // The step's ends, kept here (the observers' loops ask for them at every step) rather than
  // visited. A failed step leaves them at the last accepted step, as the steppers do.
  double previous_time() const { return previous_time_; }
  double current_time() const { return current_time_; }
  const State& current_state() const {
    if (jump_pending_) return event_state_;
    return std::visit([](const auto& st) -> const State& { return st.current_state(); }, stepper_);
  }
  const State& previous_state() const {
    return std::visit([](const auto& st) -> const State& { return st.previous_state(); }, stepper_);
  }
  // Interpolated state at t in [previous_time(), current_time()]. It may call the system
  // (DOP853's dense-output stages, once per step), so it fails as step() does.
  void state_at(double t, State& out) const {
    as_integration_error([&] { std::visit([&](const auto& st) { st.calc_state(t, out); }, stepper_); });
  }
  const S& system() const { return system_; }

  // The work since construction: RHS calls and accepted steps counted here, rejected steps,
  // Jacobians and factorisations by the steppers.
  WorkCounters counters() const {
    WorkCounters w = finished_ + stepper_work();
    w.rhs_calls += rhs_calls_;
    w.accepted_steps += accepted_steps_;
    return w;
  }

 private:
  using Steppers = DenseSteppers<S>;
  // Runs f, turning the steppers' and the system's failures into IntegrationError.
  template <class F>
  void as_integration_error(F&& f) const {
    try {
      f();
    } catch (const odeint::odeint_error& e) {
      throw IntegrationError(current_time(), step_control_failed(e.what()));
    } catch (const std::domain_error& e) {
      throw IntegrationError(current_time(), e.what());
    }
  }
  static IntegratorSettings handover_partner(const S& system, IntegratorSettings s) {
    s.stepper = StepperKind::dopri5;
    return stability_limited(system, s);
  }
  // The settings of the stepper in use: dopri5_ after a handover to dopri5, else settings_.
  const IntegratorSettings& running() const {
    return handover_ && std::holds_alternative<DenseDopri5>(stepper_) ? dopri5_ : settings_;
  }
  // `with`: settings_, or dopri5_ for a handover.
  void start(const State& x, double t, double first_step, const IntegratorSettings& with) {
    finished_ += stepper_work();  // the counts that the stepper about to be replaced kept
    stepper_ = detail::make_alternative<Steppers>(with);
    std::visit([&](auto& st) { st.initialize(x, t, first_step); }, stepper_);
    previous_time_ = current_time_ = t;
    steps_ = stalled_steps_ = 0;
    capped_steps_ = 0;
    jump_pending_ = false;
    if constexpr (HasStateJumps<S>) as_integration_error([&] { sides_ = system_.switch_sides(x); });
  }
  void start(const State& x, double t, double first_step) { start(x, t, first_step, settings_); }
  // As start, within the same step budget and stall count.
  void resume(const State& x, double t, double first_step, const IntegratorSettings& with) {
    const long steps = steps_, stalled = stalled_steps_;
    start(x, t, first_step, with);
    steps_ = steps;
    stalled_steps_ = stalled;
  }
  // See the class comment, "Handover". The state is copied: the stepper that holds it goes.
  void hand_over() {
    const double h = last_step(), cap = dopri5_.max_step;
    const bool capped = lsrk134_pays_ && h >= cap;
    if (std::holds_alternative<DenseLsrk134>(stepper_)) {
      if (!capped) resume(State(current_state()), current_time_, h, dopri5_);
    } else if (!capped) {
      capped_steps_ = 0;
    } else if (++capped_steps_ >= handover_capped_steps) {
      resume(State(current_state()), current_time_, handover_break_even * cap, settings_);
    }
  }
  double last_step() const {
    return steps_ == 0 ? settings_.initial_step
                       : std::visit([](const auto& st) { return st.current_time_step(); }, stepper_);
  }
  // See the class comment: bracket the first change of a switch's side, end the step there.
  // A step that did not move t is left to the stall check: there is no interval to bisect.
  void end_at_switch() {
    if (current_time_ == previous_time_) return;
    as_integration_error([&] {
      if (system_.switch_sides(current_state()) == sides_) return;
      double lo = previous_time_, hi = current_time_;
      for (double mid = 0.5 * (lo + hi); mid > lo && mid < hi; mid = 0.5 * (lo + hi)) {
        state_at(mid, event_state_);
        (system_.switch_sides(event_state_) == sides_ ? lo : hi) = mid;
      }
      state_at(lo, before_);
      state_at(hi, event_state_);
      before_time_ = lo;
      event_time_ = current_time_ = hi;
      jump_pending_ = true;  // sides_ follows in start(), from the jumped state
    });
  }
  // x with the pending jump applied (x is the state at the switch: event_state_ or the
  // caller's, renormalised).
  const State& jumped(const State& x) {
    jumped_ = x;
    as_integration_error([&] { system_.jump(before_, before_time_, event_state_, event_time_, jumped_); });
    return jumped_;
  }
  // Continues from the jumped state at the end of a step that end_at_switch cut short, within
  // the same step budget and stall count.
  void continue_after_jump() {
    if (!jump_pending_) return;
    resume(jumped(event_state_), event_time_, last_step(), running());
  }
  WorkCounters stepper_work() const {
    return std::visit(
        [](const auto& st) {
          WorkCounters w;
          w.rejected_steps = st.rejected_steps();
          if constexpr (requires { st.factorisations(); }) {
            w.jacobian_evaluations = st.jacobian_evaluations();
            w.factorisations = st.factorisations();
          }
          return w;
        },
        stepper_);
  }

  S system_;
  IntegratorSettings settings_;
  bool handover_;              // settings.handover, and the stepper is lsrk134
  IntegratorSettings dopri5_;  // the handover's partner: settings_ for dopri5, its own cap
  bool lsrk134_pays_;          // dopri5 has a cap, and lsrk134 may step 13/6 of it
  Steppers stepper_;
  double previous_time_ = 0.0, current_time_ = 0.0;
  long steps_ = 0;
  long stalled_steps_ = 0;  // accepted steps in a row that did not move t
  int capped_steps_ = 0;    // dopri5's accepted steps in a row at its cap (handover)
  std::int64_t rhs_calls_ = 0, accepted_steps_ = 0;
  WorkCounters finished_;  // of the steppers replaced (initialize, restart, a jump, a handover)
  // State jumps (HasStateJumps only): the sides at the step's start, and a pending jump's
  // bracket (before_ at before_time_, event_state_ at event_time_).
  std::vector<bool> sides_;
  bool jump_pending_ = false;
  double before_time_ = 0.0, event_time_ = 0.0;
  State before_, event_state_, jumped_;
};

// Integrates from (x0, t0) to t_end and calls observe(t, x) at t0, t0 + dt, ... <= t_end.
// observe may return false to stop early. Returns the final observed state. With `work`, the
// run's work counters are stored there, also when the run stops with an exception.
template <System S, class Observer>
State integrate_observed(const S& system, const State& x0, double t0, double t_end, double dt,
                         const IntegratorSettings& settings, Observer&& observe, WorkCounters* work = nullptr) {
  if (!(dt > 0.0)) throw std::invalid_argument("output interval must be positive");
  const double intervals = std::floor((t_end - t0) / dt + 1e-9);
  if (!(intervals >= 0.0 && intervals < 1e15)) throw std::invalid_argument("output sample count out of range");
  const long count = static_cast<long>(intervals) + 1;
  State x = x0;
  if (has_dense_output<S>(settings.stepper)) {
    DenseIntegrator<S> integrator(system, settings);
    struct Report {  // stores the counts on every way out
      const DenseIntegrator<S>& integrator;
      WorkCounters* work;
      ~Report() {
        if (work) *work = integrator.counters();
      }
    } report{integrator, work};
    integrator.initialize(x0, t0);
    for (long k = 0; k < count; ++k) {
      const double t = t0 + static_cast<double>(k) * dt;
      while (integrator.current_time() < t) integrator.step();
      if (k == 0) x = x0; else integrator.state_at(t, x);
      if (!observe(t, static_cast<const State&>(x))) break;
    }
    return x;
  }
  if (settings.stepper != StepperKind::rkf78) DenseIntegrator<S>(system, settings);  // throws: rodas without J
  // RKF78, which has no dense output, steps onto each output time. The controller is held by
  // reference so that a step cut short to land on an output time can be kept out of its
  // memory: that step's small error says nothing of the next one's.
  WorkCounters counted;
  struct Report {
    const WorkCounters& counted;
    WorkCounters* work;
    ~Report() {
      if (work) *work = counted;
    }
  } report{counted, work};
  const CountingSystem<S> counting{&system, &counted.rhs_calls};
  const double max_dt = max_step_or_inf(stability_limited(system, settings));
  PiStepAdjuster adjuster(max_dt);
  odeint::controlled_runge_kutta<Rkf78, ErrorChecker, std::reference_wrapper<PiStepAdjuster>> controlled(
      ErrorChecker(settings), std::ref(adjuster));
  double t = t0;
  if (!observe(t, static_cast<const State&>(x))) return x;
  double h = settings.initial_step;  // carried across output intervals: the controller's last step
  long steps = 0;
  for (long k = 1; k < count; ++k) {
    const double t_next = t0 + static_cast<double>(k) * dt;
    try {
      int rejected = 0;
      while (t < t_next) {
        double trial = std::min(h, t_next - t);
        const bool last = trial == t_next - t, cut = trial < h;  // cut: shortened to land on t_next
        const PiStepAdjuster memory = adjuster;
        if (++steps > settings.max_steps) throw step_budget_exhausted(t, settings.max_steps);
        const bool cut_to_max = !(std::abs(trial) <= max_dt);  // cut before any stage: no rejection
        if (controlled.try_step(counting, x, t, trial) == odeint::fail) {
          if (!cut_to_max) ++counted.rejected_steps;
          if (++rejected > 500) throw IntegrationError(t, "step size control failed (500 rejected steps)");
          h = trial;
          continue;
        }
        rejected = 0;
        ++counted.accepted_steps;
        // On success try_step leaves the controller's proposal for the next step in trial.
        if (!last) {
          h = trial;
        } else {
          if (cut) adjuster = memory;  // forget the cut step's error, and keep h
          t = t_next;                  // land exactly, without round-off in t
        }
      }
    } catch (const odeint::odeint_error& e) {
      throw IntegrationError(t, std::string("step size control failed (") + e.what() + ")");
    } catch (const std::domain_error& e) {
      throw IntegrationError(t, e.what());
    }
    t = t_next;
    if (!all_finite(x)) throw IntegrationError(t, "state became non-finite (NaN or Inf)");
    if constexpr (HasStateCheck<S>) {
      const std::string problem = system.check_state(x, t);
      if (!problem.empty()) throw IntegrationError(t, problem);
    }
    if (!observe(t, static_cast<const State&>(x))) break;
  }
  return x;
}

}  // namespace tether
