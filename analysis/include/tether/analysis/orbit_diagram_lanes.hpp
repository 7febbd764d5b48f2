#pragma once
// Four orbit-diagram points at once: orbit_diagram_point with each system's own section, for
// four systems integrated in the lanes of Dopri5Lanes (dopri5_lanes.hpp). The reduced model's
// Fig. 14 sweep runs this way (sweeps/sweep/orbit_diagram_task.cpp): its RHS costs a few
// nanoseconds, and a step's time is the latency of six dependent stages, which four lanes
// share.
//
// Each lane does what orbit_diagram_point does for its point, with the dopri5 stepper: the
// same checks, the same section step limit (section_settings), crossings found and located
// as poincare_section finds them (detail::step_crossing: Brent's method on the step's dense
// output), the same results, messages and work counters. A lane's point does not depend on
// the other lanes' (Dopri5Lanes); how far it lies from orbit_diagram_point's is measured in
// tests/analysis/test_orbit_diagram_lanes.cpp.
//
// `lanes` is the four systems' RHS over the lanes; systems[i] is lane i's system (its section,
// section step limit and observable), of the lanes' dimension, or null for a lane left
// unused (its point is invalid_argument, "unused lane"); each lane has its own settings
// (dopri5) and options. `stopped()` is asked before every trial step: once it is true the
// points still running fail as an interrupted integration would.
#include <array>
#include <stdexcept>
#include <string>
#include <utility>

#include "tether/analysis/orbit_diagram.hpp"
#include "tether/analysis/poincare.hpp"
#include "tether/dopri5_lanes.hpp"

namespace tether::analysis {

template <class LaneSystem, System S, class Obs, class Stopped>
  requires HasSection<S> && Observable<Obs, S> && (!HasStateCheck<S>) && (!HasStateJumps<S>)
std::array<OrbitDiagramPoint, lane_count> orbit_diagram_lanes(
    const LaneSystem& lanes, const std::array<const S*, lane_count>& systems,
    const std::array<double, lane_count>& parameters, const std::array<State, lane_count>& x0, double t0,
    const Obs& obs, const std::array<IntegratorSettings, lane_count>& settings,
    const std::array<OrbitDiagramOptions, lane_count>& options, Stopped&& stopped) {
  std::array<OrbitDiagramPoint, lane_count> points;
  std::array<IntegratorSettings, lane_count> lane_settings;
  for (int i = 0; i < lane_count; ++i) {
    if (!systems[i]) continue;
    if (settings[i].stepper != StepperKind::dopri5)
      throw std::invalid_argument("orbit_diagram_lanes integrates with dopri5 only, not " +
                                  std::string(to_string(settings[i].stepper)));
    lane_settings[i] = section_settings(*systems[i], system_section, settings[i]);
  }
  Dopri5Lanes<LaneSystem> integrator(lanes, lane_settings);

  struct Scan {
    PoincareResult result;
    double g_previous = 0.0;
    long skipped = 0;
    bool running = false;
  };
  std::array<Scan, lane_count> scans;
  std::array<PoincareOptions, lane_count> scan_options;
  for (int i = 0; i < lane_count; ++i) scan_options[i] = detail::point_scan(options[i], t0);
  State state, scratch;
  const auto finish = [&](int i, bool reached_t_max) {
    Scan& s = scans[i];
    integrator.current_state(i, state);
    detail::finish_scan(s.result, reached_t_max, scan_options[i].t_max, integrator.current_time(i), state,
                        [&](double t, State& out) { integrator.state_at(i, t, out); });
    s.running = false;
    integrator.stop(i);
  };
  // As poincare_section after an IntegrationError.
  const auto fail = [&](int i, const std::string& message) {
    detail::mark_integration_failed(scans[i].result, message);
    scans[i].result.final_time = integrator.current_time(i);
    scans[i].result.final_state.resize(0);
    scans[i].running = false;
    integrator.stop(i);
  };
  const auto done = [&](int i) {
    return scans[i].skipped == scan_options[i].transient_crossings &&
           static_cast<long>(scans[i].result.times.size()) == scan_options[i].max_crossings;
  };
  const auto reject = [&](int i, std::string message) {
    points[i].status = Status::invalid_argument;
    points[i].message = std::move(message);
  };
  int first = -1;  // the first lane that runs
  for (int i = 0; i < lane_count; ++i) {
    if (!systems[i]) {
      reject(i, "unused lane");
      continue;
    }
    if (systems[i]->dimension() != LaneSystem::dimension) {
      reject(i, "system dimension " + std::to_string(systems[i]->dimension()) + " differs from the lanes' " +
                    std::to_string(LaneSystem::dimension));
      continue;
    }
    if (!detail::start_point(points[i], *systems[i], parameters[i], x0[i], t0, obs, options[i])) continue;
    if (std::string m = detail::scan_problem(scan_options[i], t0); !m.empty()) {
      reject(i, std::move(m));
      continue;
    }
    Scan& s = scans[i];
    s.running = true;
    s.g_previous = systems[i]->section(x0[i], t0);
    integrator.initialize(i, x0[i], t0);
    if (first < 0) first = i;
    if (done(i)) finish(i, false);
    else if (!(t0 < scan_options[i].t_max)) finish(i, true);  // the scanner steps only while t < t_max
  }
  // A lane that does not run computes a copy of a running one, so that it stays finite.
  for (int i = 0; first >= 0 && i < lane_count; ++i) {
    if (scans[i].running || points[i].status == Status::ok) continue;
    integrator.initialize(i, x0[first], t0);
    integrator.stop(i);
  }

  while (integrator.any_active()) {
    if (stopped()) {
      for (int i = 0; i < lane_count; ++i) {
        if (scans[i].running) fail(i, IntegrationError(integrator.current_time(i), "interrupted by a signal").what());
      }
      break;
    }
    integrator.attempt();
    for (int i = 0; i < lane_count; ++i) {
      Scan& s = scans[i];
      if (!s.running) continue;
      if (!integrator.failure(i).empty()) {
        fail(i, integrator.failure(i));
        continue;
      }
      if (!integrator.accepted(i)) continue;
      const double t_start = integrator.previous_time(i), t_end = integrator.current_time(i);
      integrator.current_state(i, state);
      const double g0 = s.g_previous, g1 = systems[i]->section(state, t_end);
      s.g_previous = g1;
      const auto g_at = [&](double tau) {
        integrator.state_at(i, tau, scratch);
        return static_cast<double>(systems[i]->section(scratch, tau));
      };
      const PoincareOptions& want = scan_options[i];
      const bool refine = s.skipped == want.transient_crossings;
      double t = 0.0;
      switch (detail::step_crossing(t_start, t_end, g0, g1, want.direction, t_start == t0, refine, want.t_max, g_at,
                                    t)) {
        case detail::StepCrossing::none: break;
        case detail::StepCrossing::beyond_t_max: finish(i, true); continue;
        case detail::StepCrossing::found:
          if (!refine) {
            ++s.skipped;
          } else {
            integrator.state_at(i, t, scratch);
            s.result.times.push_back(t);
            s.result.states.push_back(scratch);
          }
          if (done(i)) {
            finish(i, false);
            continue;
          }
      }
      if (t_end >= want.t_max) finish(i, true);
    }
  }
  for (int i = 0; i < lane_count; ++i) {
    if (points[i].status != Status::ok) continue;  // unused, or failed before its integration
    scans[i].result.work = integrator.counters(i);
    detail::finish_point(points[i], *systems[i], obs, scans[i].result, options[i]);
  }
  return points;
}

}  // namespace tether::analysis
