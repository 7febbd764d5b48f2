// Dopri5Lanes: the orders of its steps and of its dense output on a closed-form solution, and
// its steps against DenseIntegrator's dopri5, which it mirrors.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <algorithm>
#include <memory>
#include <vector>

#include "tether/dopri5_lanes.hpp"
#include "tether/integrator.hpp"

using namespace tether;

namespace {

// x'' = −ω² x as (x, v), one ω per lane: x = cos ωt, v = −ω sin ωt from (1, 0).
struct LaneOscillator {
  static constexpr int dimension = 2;
  Lanes omega_squared;
  void operator()(const Lanes* q, Lanes* dqdt) const {
    dqdt[0] = q[1];
    dqdt[1] = -omega_squared * q[0];
  }
};

// The same oscillator for DenseIntegrator.
struct Oscillator {
  double omega_squared;
  Eigen::Index dimension() const { return 2; }
  void operator()(const State& q, State& dqdt, double) const {
    dqdt[0] = q[1];
    dqdt[1] = -omega_squared * q[0];
  }
};

State start() {
  State x(2);
  x << 1.0, 0.0;
  return x;
}

// One fixed step size per lane: a tolerance of 1e3 accepts every trial, and max_step =
// initial_step = h fixes the step.
constexpr std::array<double, lane_count> fixed_h{0.4, 0.2, 0.1, 0.05};
std::array<IntegratorSettings, lane_count> fixed_steps() {
  std::array<IntegratorSettings, lane_count> settings;
  for (int i = 0; i < lane_count; ++i) {
    settings[i].rtol = settings[i].atol = 1e3;
    settings[i].max_step = settings[i].initial_step = fixed_h[i];
  }
  return settings;
}

// The errors at the halved steps of fixed_h fall as h^power.
void check_power(const std::array<double, lane_count>& error, double power) {
  for (int i = 1; i < lane_count; ++i) {
    INFO("h = " << fixed_h[i] << ": error " << error[i] << ", against " << error[i - 1] << " at h = " << fixed_h[i - 1]);
    CHECK_THAT(std::log2(error[i - 1] / error[i]), Catch::Matchers::WithinAbs(power, 0.3));
  }
}

}  // namespace

TEST_CASE("Dopri5Lanes: steps of fixed size converge with order 5", "[integrator][lanes]") {
  // With fixed steps each lane is the Dormand-Prince 5th-order method with its own h; the
  // global error at t ≈ 10 then falls as h^5 (it stays well above round-off: 3e-9 at the
  // smallest h).
  Dopri5Lanes<LaneOscillator> lanes(LaneOscillator{lane_broadcast(1.0)}, fixed_steps());
  for (int i = 0; i < lane_count; ++i) lanes.initialize(i, start(), 0.0);
  std::array<double, lane_count> error{};
  State x;
  while (lanes.any_active()) {
    lanes.attempt();
    for (int i = 0; i < lane_count; ++i) {
      if (!lanes.active(i)) continue;
      REQUIRE(lanes.accepted(i));
      if (lanes.current_time(i) < 10.0) continue;
      lanes.current_state(i, x);
      error[i] = std::abs(x[0] - std::cos(lanes.current_time(i)));
      lanes.stop(i);
    }
  }
  check_power(error, 5.0);
  CHECK(lanes.counters(0).rejected_steps == 0);
}

TEST_CASE("Dopri5Lanes: its dense output has order 4", "[integrator][lanes][convergence]") {
  // One fixed step of h per lane from the exact state; the interpolant at 0.37 h
  // against the closed form: a continuous extension of order 4 has a local error O(h⁵), the
  // step's own end point O(h⁶). Measured on its own (not only against DenseIntegrator, below),
  // so that an error shared with Odeint's calc_state would still be seen; a cubic Hermite
  // interpolant would give 4. Measured slopes 5.05, 5.01, 5.00; the smallest error, 1.2e-10,
  // is 1e6 times round-off.
  Dopri5Lanes<LaneOscillator> lanes(LaneOscillator{lane_broadcast(1.0)}, fixed_steps());
  for (int i = 0; i < lane_count; ++i) lanes.initialize(i, start(), 0.0);
  lanes.attempt();
  std::array<double, lane_count> error{};
  State x;
  for (int i = 0; i < lane_count; ++i) {
    REQUIRE(lanes.accepted(i));
    const double t = 0.37 * fixed_h[i];
    lanes.state_at(i, t, x);
    error[i] = std::hypot(x[0] - std::cos(t), x[1] + std::sin(t));
  }
  check_power(error, 5.0);
}

TEST_CASE("Dopri5Lanes: a lane takes DenseIntegrator's dopri5 steps", "[integrator][lanes]") {
  // A first step of 2 s beyond max_step = 0.5 s is cut before any stage (no rejection), then
  // the controller takes over at 1e-8; four ω in the four lanes, each against its own
  // DenseIntegrator. The two codes compute the same sums, but the compiler fuses their
  // multiplications and additions differently, and the error estimate, a sum that cancels
  // to 1e-8 of its terms, carries that rounding into the step sizes: from the third step on
  // the times differ by about 1e-11 of the step, and the difference drifts. So the test asks
  // for the same decisions (every accepted and rejected trial, every RHS call) and for
  // times, states and dense output within the tolerance, 1e-8 (of a step; of x and v, which
  // are of order 1 and ω): measured over 300 steps, 1.8e-9 of a step and 1.2e-9.
  const std::array<double, lane_count> omega{1.0, 2.0, 3.5, 10.0};
  IntegratorSettings s;
  s.rtol = s.atol = 1e-8;
  s.max_step = 0.5;
  s.initial_step = 2.0;
  std::array<IntegratorSettings, lane_count> settings;
  settings.fill(s);
  Lanes omega_squared;
  for (int i = 0; i < lane_count; ++i) omega_squared[i] = omega[i] * omega[i];
  Dopri5Lanes<LaneOscillator> lanes(LaneOscillator{omega_squared}, settings);
  std::array<Oscillator, lane_count> systems;
  std::vector<std::unique_ptr<DenseIntegrator<Oscillator>>> alone;
  for (int i = 0; i < lane_count; ++i) {
    lanes.initialize(i, start(), 0.0);
    systems[i] = Oscillator{omega[i] * omega[i]};
    alone.push_back(std::make_unique<DenseIntegrator<Oscillator>>(systems[i], s));
    alone[i]->initialize(start(), 0.0);
  }
  double worst_time = 0.0, worst_state = 0.0;
  std::array<long, lane_count> steps{};
  State x, mid_lane, mid_alone;
  while (lanes.any_active()) {
    lanes.attempt();
    for (int i = 0; i < lane_count; ++i) {
      REQUIRE(lanes.failure(i).empty());
      if (!lanes.accepted(i)) continue;
      alone[i]->step();  // its next accepted step
      lanes.current_state(i, x);
      const double t_mid = 0.5 * (alone[i]->previous_time() + alone[i]->current_time());
      lanes.state_at(i, t_mid, mid_lane);
      alone[i]->state_at(t_mid, mid_alone);
      worst_time = std::max(worst_time, std::abs(lanes.current_time(i) - alone[i]->current_time()) /
                                            (alone[i]->current_time() - alone[i]->previous_time()));
      worst_state = std::max({worst_state, (x - alone[i]->current_state()).cwiseAbs().maxCoeff(),
                              (mid_lane - mid_alone).cwiseAbs().maxCoeff()});
      if (++steps[i] == 300) lanes.stop(i);
    }
  }
  INFO("largest time difference " << worst_time << " of a step, state difference " << worst_state);
  CHECK(worst_time < 1e-8);
  CHECK(worst_state < 1e-8);
  for (int i = 0; i < lane_count; ++i) {
    const WorkCounters w = alone[i]->counters();
    CHECK(lanes.counters(i).rhs_calls == w.rhs_calls);
    CHECK(lanes.counters(i).accepted_steps == w.accepted_steps);
    CHECK(lanes.counters(i).rejected_steps == w.rejected_steps);
  }
}
