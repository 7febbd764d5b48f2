#pragma once
// What tether's own embedded Runge-Kutta pairs (Dop853Dense, dop853.hpp; Lsrk134Dense,
// lsrk134.hpp) share: the Odeint dense-output stepper interface over tether::State
// (current_/previous_state, current_/previous_time, current_time_step) and the step control of
// odeint::controlled_runge_kutta around a method's trial step. A trial beyond the adjuster's
// limit is cut to it without being computed (no rejection); a trial whose error exceeds 1 is
// rejected with decrease_step(h, err, q − 1); 500 failed trials in one step throw
// odeint::step_adjustment_error. ErrorCheck and StepAdjust are those of controlled_runge_kutta
// (error(algebra, x, dxdt, x_err, dt); decrease_step, increase_step, check_step_size_limit,
// get_max_dt); the project uses ErrorChecker and PiStepAdjuster (integrator.hpp).
#include <boost/numeric/odeint.hpp>

#include <utility>

#include "tether/system.hpp"

namespace tether {

template <class ErrorCheck, class StepAdjust>
class EmbeddedStepper {
 public:
  using state_type = State;
  using deriv_type = State;
  using value_type = double;
  using time_type = double;
  using stepper_category = boost::numeric::odeint::dense_output_stepper_tag;

  EmbeddedStepper(const ErrorCheck& checker, const StepAdjust& adjuster) : checker_(checker), adjuster_(adjuster) {}

  const State& current_state() const { return x_; }
  double current_time() const { return t_; }
  const State& previous_state() const { return x_old_; }
  double previous_time() const { return t_old_; }
  double current_time_step() const { return dt_; }  // the next trial step
  long rejected_steps() const { return rejected_; }  // trials that failed the error test

 protected:
  // initialize's common part: the state and its time, dt0 the first trial step.
  void start(const State& x0, double t0, double dt0) {
    x_ = x0;
    x_old_.resize(x0.size());
    t_ = t_old_ = t0;
    dt_ = dt0;
    derivative_ready_ = false;
  }
  // do_step's loop: f(t_, x_) into `derivative` once after start(), then trials until one is
  // accepted; returns (previous_time(), current_time()).
  template <class System, class Trial>
  std::pair<double, double> step(System& sys, State& derivative, Trial&& trial) {
    if (!derivative_ready_) {
      sys(x_, derivative, t_);
      derivative_ready_ = true;
    }
    boost::numeric::odeint::failed_step_checker fail_checker;  // throws after 500 failed trials
    while (!trial()) fail_checker();
    return {t_old_, t_};
  }
  // True, and dt_ cut to the adjuster's limit, for a trial step beyond it.
  bool cut_to_limit() {
    if (adjuster_.check_step_size_limit(dt_)) return false;
    dt_ = adjuster_.get_max_dt();
    return true;
  }
  // True, and dt_ the next trial, for a trial step h that fails the error test. As
  // controlled_runge_kutta: a NaN error is accepted, and the caller sees the NaN state.
  bool rejected(double h, double err, unsigned short error_order) {
    if (!(err > 1.0)) return false;
    dt_ = adjuster_.decrease_step(h, err, error_order);
    ++rejected_;
    return true;
  }

  ErrorCheck checker_;
  StepAdjust adjuster_;
  State x_, x_old_;  // y_{n+1} and y_n
  double t_ = 0.0, t_old_ = 0.0, dt_ = 0.0;
  bool derivative_ready_ = false;  // the derivative at (t_, x_) is the method's
  long rejected_ = 0;
};

}  // namespace tether
