#pragma once
// Dormand-Prince 5(4) with dense output for four independent integrations at once, one per
// lane of Lanes (lanes.hpp): the lane sweep of `tether bifurcation` on the reduced model.
//
// Each lane is the integration that DenseIntegrator with the dopri5 stepper would run:
// Odeint's runge_kutta_dopri5 stages, error estimate and 4th-order dense output (the same
// coefficients and sums, in the same order), ErrorChecker's measure
//   err = max_i |err_i| / (atol + rtol (|x_i| + |h| |ẋ_i|)),
// the PI controller (PiStepAdjuster), the step limit max_step, the step budget, the stall
// check and the non-finite check. Only the stages are shared: every lane has its own time,
// step size and controller, and attempt() advances each by one trial step, accepted or
// rejected on its own. A lane's arithmetic is elementwise, so its result does not depend on
// the other lanes. Whether its bits equal DenseIntegrator's depends on how the compiler
// fuses multiplications and additions in the two codes; tests/analysis/test_orbit_diagram_lanes
// measures the difference.
//
// The system: `static constexpr int dimension` and an autonomous RHS over the lanes,
// operator()(const Lanes* q, Lanes* dqdt) with q[c][i] component c of lane i.
// [Dormand & Prince, J. Comput. Appl. Math. 6, 1980; Hairer, Nørsett & Wanner, Solving ODEs I,
// §II.5-6.]
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#include "tether/integrator.hpp"
#include "tether/lanes.hpp"
#include "tether/work_counters.hpp"

namespace tether {

template <class Sys>
class Dopri5Lanes {
 public:
  static constexpr int dimension = Sys::dimension;

  Dopri5Lanes(const Sys& system, const std::array<IntegratorSettings, lane_count>& settings)
      : system_(system), settings_(settings) {
    for (int i = 0; i < lane_count; ++i) {
      atol_[i] = settings[i].atol;
      rtol_[i] = settings[i].rtol;
    }
  }

  // Starts lane i afresh from (x, t), as DenseIntegrator::initialize.
  void initialize(int i, const State& x, double t) {
    for (int c = 0; c < dimension; ++c) x_[c][i] = x[c];
    t_[i] = previous_t_[i] = t;
    dt_[i] = settings_[i].initial_step;
    controller_[i] = PiStepAdjuster(max_step_or_inf(settings_[i]));
    active_[i] = true;
    fresh_[i] = true;
    steps_[i] = stalled_[i] = trials_[i] = 0;
    failure_[i].clear();
  }
  // Lane i takes no more steps (its integration is done, or failed).
  void stop(int i) { active_[i] = fresh_[i] = false; }
  bool active(int i) const { return active_[i]; }
  bool any_active() const { return active_[0] || active_[1] || active_[2] || active_[3]; }

  // One trial step on every active lane. A lane whose step was accepted has accepted(i);
  // one that failed (the reasons DenseIntegrator throws IntegrationError for) is stopped,
  // with failure(i) the error's message.
  void attempt() {
    for (int i = 0; i < lane_count; ++i) {
      accepted_[i] = false;
      if (active_[i] && trials_[i] == 0 && ++steps_[i] > settings_[i].max_steps) {  // a new step() begins
        fail(i, step_budget_exhausted(t_[i], settings_[i].max_steps));
      }
    }
    derivatives_of_fresh_lanes();
    LaneMask run{};
    for (int i = 0; i < lane_count; ++i) {
      run[i] = active_[i] ? -1 : 0;
      if (!active_[i]) continue;
      if (!controller_[i].check_step_size_limit(dt_[i])) {  // a cut: one trial of Odeint's, no rejection
        dt_[i] = controller_[i].get_max_dt();
        ++trials_[i];
      }
      counters_[i].rhs_calls += 6;
    }
    stages();
    error_and_control(run);
  }
  bool accepted(int i) const { return accepted_[i]; }
  const std::string& failure(int i) const { return failure_[i]; }

  double previous_time(int i) const { return previous_t_[i]; }
  double current_time(int i) const { return t_[i]; }
  void current_state(int i, State& out) const {
    out.resize(dimension);
    for (int c = 0; c < dimension; ++c) out[c] = x_[c][i];
  }
  // Lane i's state at t in [previous_time(i), current_time(i)], from its last accepted
  // step, until its next attempt(): Odeint's runge_kutta_dopri5::calc_state.
  void state_at(int i, double t, State& out) const {
    const double dt = t_[i] - previous_t_[i];
    const double theta = (t - previous_t_[i]) / dt;
    const double X1 = 5.0 * (2558722523.0 - 31403016.0 * theta) / 11282082432.0;
    const double X3 = 100.0 * (882725551.0 - 15701508.0 * theta) / 32700410799.0;
    const double X4 = 25.0 * (443332067.0 - 31403016.0 * theta) / 1880347072.0;
    const double X5 = 32805.0 * (23143187.0 - 3489224.0 * theta) / 199316789632.0;
    const double X6 = 55.0 * (29972135.0 - 7076736.0 * theta) / 822651844.0;
    const double X7 = 10.0 * (7414447.0 - 829305.0 * theta) / 29380423.0;
    const double theta_m_1 = theta - 1.0, theta_sq = theta * theta;
    const double A = theta_sq * (3.0 - 2.0 * theta), B = theta_sq * theta_m_1;
    const double C = theta_sq * theta_m_1 * theta_m_1, D = theta * theta_m_1 * theta_m_1;
    const double w1 = dt * (A * c1 - C * X1 + D), w3 = dt * (A * c3 + C * X3), w4 = dt * (A * c4 - C * X4);
    const double w5 = dt * (A * c5 + C * X5), w6 = dt * (A * c6 - C * X6), w7 = dt * (B + C * X7);
    out.resize(dimension);
    for (int c = 0; c < dimension; ++c) {
      out[c] = x_old_[c][i] + w1 * k1_old_[c][i] + w3 * k3_[c][i] + w4 * k4_[c][i] + w5 * k5_[c][i] +
               w6 * k6_[c][i] + w7 * k1_[c][i];
    }
  }
  const WorkCounters& counters(int i) const { return counters_[i]; }

 private:
  // The 5th-order weights, which the dense output's θ-polynomials also use (Odeint's b1-b6).
  static constexpr double c1 = 35.0 / 384, c3 = 500.0 / 1113, c4 = 125.0 / 192, c5 = -2187.0 / 6784, c6 = 11.0 / 84;

  // The first derivative of lanes just initialised (one RHS call each, as DenseDopri5).
  void derivatives_of_fresh_lanes() {
    if (!(fresh_[0] || fresh_[1] || fresh_[2] || fresh_[3])) return;
    Lanes k[dimension];
    system_(x_, k);
    for (int i = 0; i < lane_count; ++i) {
      if (!fresh_[i] || !active_[i]) continue;
      for (int c = 0; c < dimension; ++c) k1_[c][i] = k[c][i];
      ++counters_[i].rhs_calls;
      fresh_[i] = false;
    }
  }

  // runge_kutta_dopri5::do_step_impl, lane by lane. Odeint's sums start with 1.0 · x, which
  // is x exactly; they are written here without it.
  void stages() {
    constexpr double b21 = 1.0 / 5, b31 = 3.0 / 40, b32 = 9.0 / 40, b41 = 44.0 / 45, b42 = -56.0 / 15,
                     b43 = 32.0 / 9;
    constexpr double b51 = 19372.0 / 6561, b52 = -25360.0 / 2187, b53 = 64448.0 / 6561, b54 = -212.0 / 729;
    constexpr double b61 = 9017.0 / 3168, b62 = -355.0 / 33, b63 = 46732.0 / 5247, b64 = 49.0 / 176,
                     b65 = -5103.0 / 18656;
    const Lanes dt = dt_;
    Lanes tmp[dimension];
    for (int c = 0; c < dimension; ++c) tmp[c] = x_[c] + (dt * b21) * k1_[c];
    system_(tmp, k2_);
    for (int c = 0; c < dimension; ++c) tmp[c] = x_[c] + (dt * b31) * k1_[c] + (dt * b32) * k2_[c];
    system_(tmp, k3_);
    for (int c = 0; c < dimension; ++c)
      tmp[c] = x_[c] + (dt * b41) * k1_[c] + (dt * b42) * k2_[c] + (dt * b43) * k3_[c];
    system_(tmp, k4_);
    for (int c = 0; c < dimension; ++c)
      tmp[c] = x_[c] + (dt * b51) * k1_[c] + (dt * b52) * k2_[c] + (dt * b53) * k3_[c] + (dt * b54) * k4_[c];
    system_(tmp, k5_);
    for (int c = 0; c < dimension; ++c) {
      tmp[c] = x_[c] + (dt * b61) * k1_[c] + (dt * b62) * k2_[c] + (dt * b63) * k3_[c] + (dt * b64) * k4_[c] +
               (dt * b65) * k5_[c];
    }
    system_(tmp, k6_);
    for (int c = 0; c < dimension; ++c) {
      x_new_[c] = x_[c] + (dt * c1) * k1_[c] + (dt * c3) * k3_[c] + (dt * c4) * k4_[c] + (dt * c5) * k5_[c] +
                  (dt * c6) * k6_[c];
    }
    system_(x_new_, k7_);
  }

  // The error estimate and ErrorChecker's measure for all lanes; then each lane's
  // controller, as Odeint's controlled_runge_kutta::try_step and DenseIntegrator::step.
  void error_and_control(const LaneMask& run) {
    constexpr double dc1 = c1 - 5179.0 / 57600, dc3 = c3 - 7571.0 / 16695, dc4 = c4 - 393.0 / 640,
                     dc5 = c5 - -92097.0 / 339200, dc6 = c6 - 187.0 / 2100, dc7 = -1.0 / 40;
    const Lanes dt = dt_, abs_dt = lane_abs(dt);
    Lanes err = lane_broadcast(0.0);
    for (int c = 0; c < dimension; ++c) {
      const Lanes e = (dt * dc1) * k1_[c] + (dt * dc3) * k3_[c] + (dt * dc4) * k4_[c] + (dt * dc5) * k5_[c] +
                      (dt * dc6) * k6_[c] + (dt * dc7) * k7_[c];
      const Lanes ratio = lane_abs(e) / (atol_ + rtol_ * (lane_abs(x_[c]) + abs_dt * lane_abs(k1_[c])));
      // The largest ratio. A NaN one (a non-finite state) is skipped here, where Eigen's
      // maxCoeff may return it; such a lane fails either way, by its state or its step size.
      err = lane_select(ratio > err, ratio, err);
    }
    LaneMask accept{};
    for (int i = 0; i < lane_count; ++i) {
      if (!run[i]) continue;
      if (trials_[i]++ >= max_trials) {  // Odeint's failed_step_checker, after every trial
        fail(i, step_control_failed(trial_limit_text(max_trials)));
        continue;
      }
      if (err[i] > 1.0) {
        dt_[i] = controller_[i].decrease_step(dt_[i], err[i], 4);
        ++counters_[i].rejected_steps;
        continue;
      }
      accept[i] = -1;
      trials_[i] = 0;
      previous_t_[i] = t_[i];
      t_[i] += dt_[i];
      dt_[i] = controller_[i].increase_step(dt_[i], err[i], 5);
    }
    if (!lane_any(accept)) return;
    for (int c = 0; c < dimension; ++c) {
      x_old_[c] = lane_select(accept, x_[c], x_old_[c]);
      k1_old_[c] = lane_select(accept, k1_[c], k1_old_[c]);
      x_[c] = lane_select(accept, x_new_[c], x_[c]);
      k1_[c] = lane_select(accept, k7_[c], k1_[c]);
    }
    for (int i = 0; i < lane_count; ++i) {
      if (accept[i]) after_accepted_step(i);
    }
  }

  // DenseIntegrator::step's checks after a step.
  void after_accepted_step(int i) {
    accepted_[i] = true;
    ++counters_[i].accepted_steps;
    if (t_[i] != previous_t_[i]) {
      stalled_[i] = 0;
    } else if (++stalled_[i] >= max_stalled_steps) {
      return fail(i, step_stalled(t_[i], dt_[i]));
    }
    bool finite = true;
    for (int c = 0; c < dimension; ++c) finite = finite && std::isfinite(x_[c][i]);
    if (!finite) fail(i, IntegrationError(t_[i], "state became non-finite (NaN or Inf)"));
  }
  void fail(int i, const std::string& cause) { fail(i, IntegrationError(t_[i], cause)); }
  void fail(int i, const IntegrationError& e) {
    failure_[i] = e.what();
    active_[i] = accepted_[i] = false;
  }

  Sys system_;
  std::array<IntegratorSettings, lane_count> settings_;
  Lanes atol_, rtol_;
  Lanes x_[dimension]{}, x_new_[dimension]{}, x_old_[dimension]{};
  Lanes k1_[dimension]{}, k2_[dimension]{}, k3_[dimension]{}, k4_[dimension]{}, k5_[dimension]{}, k6_[dimension]{},
      k7_[dimension]{}, k1_old_[dimension]{};
  Lanes t_{}, previous_t_{}, dt_{};
  std::array<PiStepAdjuster, lane_count> controller_{PiStepAdjuster(0.0), PiStepAdjuster(0.0), PiStepAdjuster(0.0),
                                                     PiStepAdjuster(0.0)};
  std::array<bool, lane_count> active_{}, fresh_{}, accepted_{};
  static constexpr int max_trials = 500;              // per step, as Odeint's failed_step_checker
  std::array<long, lane_count> steps_{}, stalled_{}, trials_{};  // trials_: of the step under way
  std::array<std::string, lane_count> failure_;
  std::array<WorkCounters, lane_count> counters_{};
};

}  // namespace tether
