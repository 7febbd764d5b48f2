#pragma once
// Orbit (bifurcation) diagram over a parameter grid (physics.md §7).
//
// For each grid value p: sys = make_system(p); integrate from the seed state, discard the
// first N_tr crossings of the section (by default the system's own, sys.section(x, t), perigee
// passage for the tether models; or any section argument of poincare.hpp), then record
// obs(sys, x, t) at the next N crossings, located exactly
// as in poincare.hpp.
//
// Seeds:
//   fixed         every point starts from (x0, t0), as in the paper;
//   continuation  each point starts from the previous grid point's final state and time
//                 (the state at its last recorded crossing, so the seed lies on the section),
//                 sweeping in the order the grid is given (reverse the grid to sweep down).
//                 After a failed point the next one falls back to (x0, t0).
// A failure (integration error, too few crossings within max_duration, make_system throwing)
// is recorded in that point's status and message, and the sweep goes on.
//
// orbit_diagram_point() is the unit of work of the parallel sweep driver: it depends on its
// arguments only (no shared state), so it can be called concurrently from OpenMP threads or
// MPI ranks, each with its own system, and gives the same bits whatever the thread count.
#include <Eigen/Core>

#include <algorithm>
#include <concepts>
#include <exception>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "tether/analysis/poincare.hpp"
#include "tether/analysis/status.hpp"
#include "tether/integrator.hpp"
#include "tether/system.hpp"

namespace tether::analysis {

enum class InitialStatePolicy { fixed, continuation };

struct OrbitDiagramOptions {
  Direction direction = Direction::upward;  // which crossings of the section count
  long transient_crossings = 100;           // N_tr, discarded
  long samples = 100;                       // N, recorded
  double max_duration = std::numeric_limits<double>::infinity();  // per point, from its seed time [time]
  InitialStatePolicy initial_state = InitialStatePolicy::fixed;
};

struct OrbitDiagramPoint {
  double parameter = std::numeric_limits<double>::quiet_NaN();
  Matrix samples;         // N × (observable size), rows past `recorded` are NaN
  Eigen::VectorXd times;  // N crossing times, NaN-padded likewise
  long recorded = 0;
  State initial_state;    // the seed actually used
  double initial_time = std::numeric_limits<double>::quiet_NaN();
  State final_state;      // state at the last recorded crossing (empty unless status is ok)
  double final_time = std::numeric_limits<double>::quiet_NaN();
  Status status = Status::ok;
  std::string message;
  WorkCounters work;      // of the point's integration (transient and recorded passages)
};

struct OrbitDiagramResult {
  std::vector<OrbitDiagramPoint> points;  // in grid order
  long failed = 0;                        // points whose status is not ok
  Status status = Status::ok;             // ok if every point is; else the first failure's status
  std::string message;
};

template <class F, class S>
concept Observable = requires(const F& obs, const S& sys, const State& x, double t) {
  { obs(sys, x, t) } -> std::convertible_to<Eigen::VectorXd>;
};

namespace detail {

// A point before its integration: the checks of the options and of x0, and the NaN samples
// of the observable's size. False when the point has failed already.
template <System S, class Obs>
bool start_point(OrbitDiagramPoint& point, const S& sys, double parameter, const State& x0, double t0,
                 const Obs& obs, const OrbitDiagramOptions& options) {
  point.parameter = parameter;
  point.initial_state = x0;
  point.initial_time = t0;
  const auto fail = [&](std::string message) {
    point.status = Status::invalid_argument;
    point.message = std::move(message);
    return false;
  };
  if (options.samples < 0) return fail(describe("samples", options.samples, "[0, inf)"));
  if (!(options.max_duration > 0.0)) return fail(describe("max_duration", options.max_duration, "(0, inf]"));
  if (x0.size() != sys.dimension()) {
    return fail("initial state size " + std::to_string(x0.size()) + " differs from the system dimension " +
                std::to_string(sys.dimension()));
  }
  const Eigen::VectorXd first = obs(sys, x0, t0);  // fixes the observable size before any crossing
  point.samples = Matrix::Constant(options.samples, first.size(), std::numeric_limits<double>::quiet_NaN());
  point.times = Eigen::VectorXd::Constant(options.samples, std::numeric_limits<double>::quiet_NaN());
  return true;
}

// The scan that a point asks for: N_tr crossings skipped, N recorded, up to t0 + max_duration.
inline PoincareOptions point_scan(const OrbitDiagramOptions& options, double t0) {
  PoincareOptions scan;
  scan.direction = options.direction;
  scan.max_crossings = options.samples;
  scan.transient_crossings = options.transient_crossings;
  scan.t_max = t0 + options.max_duration;
  return scan;
}

// The point from its scan: the observable at each recorded crossing, and the status.
template <System S, class Obs>
void finish_point(OrbitDiagramPoint& point, const S& sys, const Obs& obs, const PoincareResult& crossings,
                  const OrbitDiagramOptions& options) {
  const auto fail = [&](Status status, std::string message) {
    point.status = status;
    point.message = std::move(message);
    point.final_state.resize(0);
  };
  point.work = crossings.work;
  point.recorded = static_cast<long>(crossings.times.size());
  for (long i = 0; i < point.recorded; ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    const Eigen::VectorXd value = obs(sys, crossings.states[static_cast<std::size_t>(i)], crossings.times[static_cast<std::size_t>(i)]);
    if (value.size() != point.samples.cols()) {
      return fail(Status::invalid_argument, "observable size changed from " + std::to_string(point.samples.cols()) +
                                                " to " + std::to_string(value.size()));
    }
    point.samples.row(row) = value.transpose();
    point.times[row] = crossings.times[static_cast<std::size_t>(i)];
  }
  if (crossings.status != Status::ok) return fail(crossings.status, crossings.message);
  if (point.recorded < options.samples) {
    return fail(Status::not_converged, "only " + std::to_string(point.recorded) + " of " +
                                           std::to_string(options.samples) + " samples (after " +
                                           std::to_string(options.transient_crossings) +
                                           " transient crossings) within max_duration = " + number(options.max_duration));
  }
  point.final_state = crossings.final_state;
  point.final_time = crossings.final_time;
  point.message = crossings.message;
}

}  // namespace detail

// One grid point: N_tr crossings discarded, N observed. `parameter` is only recorded.
// `section`: system_section, a Hyperplane or a callable g(x, t) (poincare.hpp).
template <System S, class G, class Obs>
  requires SectionFor<G, S> && Observable<Obs, S>
OrbitDiagramPoint orbit_diagram_point(const S& sys, double parameter, const State& x0, double t0, const G& section,
                                      const Obs& obs, const IntegratorSettings& settings,
                                      const OrbitDiagramOptions& options) {
  OrbitDiagramPoint point;
  if (!detail::start_point(point, sys, parameter, x0, t0, obs, options)) return point;
  const PoincareResult crossings = poincare_section(sys, x0, t0, section_function(sys, section),
                                                      section_settings(sys, section, settings),
                                                      detail::point_scan(options, t0));
  detail::finish_point(point, sys, obs, crossings, options);
  return point;
}

// The system's own section.
template <System S, class Obs>
  requires HasSection<S> && Observable<Obs, S>
OrbitDiagramPoint orbit_diagram_point(const S& sys, double parameter, const State& x0, double t0, const Obs& obs,
                                      const IntegratorSettings& settings, const OrbitDiagramOptions& options) {
  return orbit_diagram_point(sys, parameter, x0, t0, system_section, obs, settings, options);
}

// The whole sweep, sequentially, in grid order. make_system(p) builds each point's system; its
// exceptions (e.g. a rejected parameter value) are recorded as invalid_argument. `section`:
// system_section (each point's own), a Hyperplane or a callable g(x, t), the same for every point.
template <class MakeSystem, class G, class Obs>
OrbitDiagramResult orbit_diagram(const std::vector<double>& grid, MakeSystem&& make_system, const State& x0, double t0,
                                 const G& section, const Obs& obs, const IntegratorSettings& settings,
                                 const OrbitDiagramOptions& options) {
  using S = std::decay_t<std::invoke_result_t<MakeSystem&, double>>;
  static_assert(SectionFor<G, S>, "section must be system_section (for a System with section(x, t)), a Hyperplane "
                                  "or a callable g(x, t)");
  static_assert(Observable<Obs, S>, "obs(sys, x, t) must return an Eigen vector");

  OrbitDiagramResult result;
  result.points.reserve(grid.size());
  const OrbitDiagramPoint* previous = nullptr;
  for (const double p : grid) {
    const bool seeded = options.initial_state == InitialStatePolicy::continuation && previous != nullptr &&
                        previous->status == Status::ok;
    const State& seed = seeded ? previous->final_state : x0;
    const double seed_time = seeded ? previous->final_time : t0;
    OrbitDiagramPoint point;
    std::optional<S> sys;
    try {
      sys.emplace(make_system(p));
    } catch (const std::exception& e) {
      point.parameter = p;
      point.initial_state = seed;
      point.initial_time = seed_time;
      point.status = Status::invalid_argument;
      point.message = "make_system(" + detail::number(p) + ") failed: " + e.what();
    }
    if (sys) point = orbit_diagram_point(*sys, p, seed, seed_time, section, obs, settings, options);
    if (point.status != Status::ok) {
      if (result.failed == 0) {
        result.status = point.status;
        result.message = "first failure at parameter " + detail::number(p) + ": " + point.message;
      }
      ++result.failed;
    }
    result.points.push_back(std::move(point));
    previous = &result.points.back();
  }
  // Points that never got a system have no observable size: give them the common NaN shape.
  Eigen::Index width = 0;
  for (const OrbitDiagramPoint& point : result.points) width = std::max(width, point.samples.cols());
  for (OrbitDiagramPoint& point : result.points) {
    if (point.samples.size() == 0) {
      point.samples = Matrix::Constant(std::max(0L, options.samples), width, std::numeric_limits<double>::quiet_NaN());
      point.times = Eigen::VectorXd::Constant(std::max(0L, options.samples), std::numeric_limits<double>::quiet_NaN());
    }
  }
  if (result.failed == 0) result.message = std::to_string(grid.size()) + " points, all ok";
  else result.message = std::to_string(result.failed) + " of " + std::to_string(grid.size()) + " points failed; " + result.message;
  return result;
}

// The same with each point's own section.
template <class MakeSystem, class Obs>
OrbitDiagramResult orbit_diagram(const std::vector<double>& grid, MakeSystem&& make_system, const State& x0, double t0,
                                 const Obs& obs, const IntegratorSettings& settings,
                                 const OrbitDiagramOptions& options) {
  return orbit_diagram(grid, std::forward<MakeSystem>(make_system), x0, t0, system_section, obs, settings, options);
}

}  // namespace tether::analysis
