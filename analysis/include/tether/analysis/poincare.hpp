#pragma once
// Poincaré sections as located events, and the stroboscopic map.
//
// A section is a smooth scalar g(x, t); an event is a zero crossing of g in the chosen
// direction (upward: g goes from < 0 to >= 0; downward: from > 0 to <= 0; both). The
// section is either a hyperplane, g = n·x − c, or the system's own `section(x, t)`
// (HasSection; perigee passage for the tether models), or any callable double(x, t).
//
// Location: g is evaluated at the end of every accepted step of the Dormand–Prince dense
// output integrator; a sign change between consecutive steps brackets a crossing, which is
// then refined to machine precision in t by Brent's method on g(x̃(t), t), where x̃ is the
// step's dense-output interpolant (4th order, as accurate as the steps themselves). The
// crossing state is x̃(t*), never the nearest step. [Brent, Algorithms for Minimization
// without Derivatives, 1973, ch. 4; Hairer, Nørsett & Wanner, Solving ODEs I, §II.6.]
//
// Limitation: two crossings inside one step cancel and go unseen. Bound the step
// (IntegratorSettings::max_step) below about half the shortest return time to the section;
// a system's own section does it when it declares section_step_limit() (section_settings).
// A start exactly on the section (g(x0, t0) = 0) is not counted as a crossing.
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <concepts>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "tether/analysis/status.hpp"
#include "tether/integrator.hpp"
#include "tether/system.hpp"

namespace tether::analysis {

enum class Direction { upward = 1, downward = -1, both = 0 };

// g(x, t) = normal·x − offset
struct Hyperplane {
  State normal;
  double offset = 0.0;
  double operator()(const State& x, double /*t*/) const { return normal.dot(x) - offset; }
};

template <class F>
concept SectionFunction = std::regular_invocable<const F&, const State&, double> &&
                          std::convertible_to<std::invoke_result_t<const F&, const State&, double>, double>;

// The section argument that every analysis taking a section accepts (poincare_section,
// orbit_diagram, periodic_orbit, continue_periodic_orbit): `system_section` (the system's own
// sys.section(x, t); in a sweep, each point's system), a Hyperplane, or any callable g(x, t).
struct SystemSection {};
inline constexpr SystemSection system_section{};

template <class G, class S>
concept SectionFor = (std::same_as<G, SystemSection> && HasSection<S>) || SectionFunction<G>;

// The section as a callable g(x, t) for the system `sys`.
template <System S, class G>
  requires SectionFor<G, S>
auto section_function(const S& sys, const G& section) {
  if constexpr (std::same_as<G, SystemSection>) {
    return [&sys](const State& x, double t) { return static_cast<double>(sys.section(x, t)); };
  } else {
    return section;
  }
}

// The settings for scanning `section`: a system's own section with a step limit
// (HasSectionStepLimit) bounds max_step by it, so that no crossing is stepped over.
template <System S, class G>
  requires SectionFor<G, S>
IntegratorSettings section_settings(const S& sys, const G&, IntegratorSettings settings) {
  if constexpr (std::same_as<G, SystemSection> && HasSectionStepLimit<S>) {
    const double limit = sys.section_step_limit();
    if (!(limit > 0.0)) throw std::invalid_argument("section_step_limit() must be positive");
    if (!(settings.max_step > 0.0 && settings.max_step <= limit)) settings.max_step = limit;
  }
  return settings;
}

struct PoincareOptions {
  Direction direction = Direction::upward;
  long max_crossings = 1000;  // recorded crossings after which the scan stops (>= 0)
  double t_max = std::numeric_limits<double>::infinity();  // absolute end time of the scan
  long transient_crossings = 0;  // crossings counted but not recorded before the first recorded one
  ProgressCallback progress;     // hears the time after each step
};

struct PoincareResult {
  std::vector<double> times;   // crossing (or sampling) times
  std::vector<State> states;   // full states at those times
  double final_time = std::numeric_limits<double>::quiet_NaN();  // where the scan stopped
  State final_state;           // state at final_time (empty after an integration failure)
  Status status = Status::ok;
  std::string message;
  WorkCounters work;           // of the integration, up to where it stopped
};

namespace detail {

// Brent's method for a root of g in the bracket [a, b], g(a)·g(b) <= 0, to |Δt| <= tol
// (plus 2ε|t|). Returns the iterate with the smallest |g| (Brent 1973, routine `zero`).
template <class G>
double brent_root(G&& g, double a, double b, double ga, double gb, double tol) {
  constexpr double eps = std::numeric_limits<double>::epsilon();
  double c = a, gc = ga;
  double d = b - a, e = d;
  for (int iteration = 0; iteration < 200; ++iteration) {
    if ((gb > 0.0 && gc > 0.0) || (gb < 0.0 && gc < 0.0)) {
      c = a;
      gc = ga;
      d = e = b - a;
    }
    if (std::abs(gc) < std::abs(gb)) {  // keep b the best estimate
      a = b;
      b = c;
      c = a;
      ga = gb;
      gb = gc;
      gc = ga;
    }
    const double tol1 = 2.0 * eps * std::abs(b) + 0.5 * tol;
    const double xm = 0.5 * (c - b);
    if (std::abs(xm) <= tol1 || gb == 0.0) return b;
    if (std::abs(e) >= tol1 && std::abs(ga) > std::abs(gb)) {
      // inverse quadratic interpolation, or the secant when only two points are distinct
      const double s = gb / ga;
      double p, q;
      if (a == c) {
        p = 2.0 * xm * s;
        q = 1.0 - s;
      } else {
        const double qq = ga / gc;
        const double r = gb / gc;
        p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
        q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
      }
      if (p > 0.0) q = -q;
      p = std::abs(p);
      if (2.0 * p < std::min(3.0 * xm * q - std::abs(tol1 * q), std::abs(e * q))) {
        e = d;
        d = p / q;
      } else {  // interpolation would leave the bracket or converge too slowly: bisect
        d = xm;
        e = d;
      }
    } else {
      d = xm;
      e = d;
    }
    a = b;
    ga = gb;
    b += std::abs(d) > tol1 ? d : std::copysign(tol1, xm);
    gb = g(b);
  }
  return b;
}

inline bool is_crossing(double g_before, double g_after, Direction direction) {
  const bool up = g_before < 0.0 && g_after >= 0.0;
  const bool down = g_before > 0.0 && g_after <= 0.0;
  switch (direction) {
    case Direction::upward: return up;
    case Direction::downward: return down;
    case Direction::both: return up || down;
  }
  return false;
}

// What one accepted step, from (t0, g0) to (t1, g1) with g the section, holds for a scan:
// no crossing; a crossing at or before t_max; or one beyond t_max. A crossing is located
// (t set to it) by Brent's method on g_at(τ), the section on the step's dense output, when
// `refine`, or when it has to be to compare it with t_max; with refine = false only the
// bracketing step is found (enough for counting transient crossings). `first_step`: the
// step starts the scan, whose start is not a crossing (below).
enum class StepCrossing { none, found, beyond_t_max };
template <class G>
StepCrossing step_crossing(double t0, double t1, double g0, double g1, Direction direction, bool first_step,
                           bool refine, double t_max, G&& g_at, double& t) {
  if (!is_crossing(g0, g1, direction)) return StepCrossing::none;
  if (!refine && !first_step) {
    if (t1 <= t_max) return StepCrossing::found;  // the crossing lies in (t0, t1], so before t_max
    // the crossing may lie on either side of t_max: locate it to decide
  }
  const double tol = 4.0 * std::numeric_limits<double>::epsilon() * std::max({std::abs(t0), std::abs(t1), t1 - t0});
  const double tc = g1 == 0.0 ? t1 : brent_root(g_at, t0, t1, g0, g1, tol);
  // A scan that starts on the section (a restart from a located crossing, where g is
  // zero only to rounding, of either sign) must not report that crossing again.
  if (first_step && tc - t0 <= 2.0 * tol) return StepCrossing::none;
  if (tc > t_max) return StepCrossing::beyond_t_max;
  t = tc;
  return StepCrossing::found;
}

// Walks a DenseIntegrator step by step and reports successive crossings of a section.
// The integrator must be initialised; IntegrationError propagates to the caller.
template <System S, SectionFunction Section>
class SectionScanner {
 public:
  SectionScanner(DenseIntegrator<S>& integrator, const Section& section, Direction direction,
                 ProgressCallback progress = {})
      : integrator_(integrator), section_(section), direction_(direction), progress_(std::move(progress)),
        start_time_(integrator.current_time()),
        g_prev_(section_(integrator.current_state(), start_time_)) {}

  // Advances to the next crossing at a time <= t_max. On success returns true and, if
  // `refine`, sets (t, x) to the located crossing (step_crossing). Returns false, with the
  // integrator at or beyond t_max, when t_max comes first.
  bool next(double t_max, bool refine, double& t, State& x) {
    while (integrator_.current_time() < t_max) {
      integrator_.step();
      if (progress_) progress_(integrator_.current_time());
      const double t0 = integrator_.previous_time();
      const double t1 = integrator_.current_time();
      const double g0 = g_prev_;
      const double g1 = section_(integrator_.current_state(), t1);
      g_prev_ = g1;
      const auto g_at = [&](double tau) {
        integrator_.state_at(tau, scratch_);
        return static_cast<double>(section_(static_cast<const State&>(scratch_), tau));
      };
      switch (step_crossing(t0, t1, g0, g1, direction_, t0 == start_time_, refine, t_max, g_at, t)) {
        case StepCrossing::none: continue;
        case StepCrossing::beyond_t_max: return false;
        case StepCrossing::found:
          if (refine) integrator_.state_at(t, x);
          return true;
      }
    }
    return false;
  }

 private:
  DenseIntegrator<S>& integrator_;
  const Section& section_;
  Direction direction_;
  ProgressCallback progress_;
  double start_time_;
  double g_prev_;
  State scratch_;
};

// What is wrong with a scan's options, or empty.
inline std::string scan_problem(const PoincareOptions& options, double t0) {
  if (options.max_crossings < 0) return describe("max_crossings", options.max_crossings, "[0, inf)");
  if (options.transient_crossings < 0) return describe("transient_crossings", options.transient_crossings, "[0, inf)");
  if (!(options.t_max >= t0)) return describe("t_max", options.t_max, "[t0, inf]");
  return "";
}

// A scan's end: where it stopped and why. reached_t_max: at t_max, from the integrator at
// current_time >= t_max (interpolated back by state_at) or at t_max = t0; otherwise at the
// last recorded crossing (or where the scan started, with none recorded).
template <class StateAt>
void finish_scan(PoincareResult& result, bool reached_t_max, double t_max, double current_time,
                 const State& current_state, StateAt&& state_at) {
  if (reached_t_max) {
    result.final_time = t_max;
    if (current_time > t_max) {
      state_at(t_max, result.final_state);
    } else {
      result.final_time = current_time;  // t_max == t0
      result.final_state = current_state;
    }
    result.message = "t_max reached after " + std::to_string(result.times.size()) + " recorded crossings";
  } else {
    result.final_time = result.times.empty() ? current_time : result.times.back();
    result.final_state = result.states.empty() ? current_state : result.states.back();
    result.message = "recorded " + std::to_string(result.times.size()) + " crossings";
  }
}

}  // namespace detail

// Crossings of `section` along the trajectory from (x0, t0).
template <System S, SectionFunction Section>
PoincareResult poincare_section(const S& sys, const State& x0, double t0, const Section& section,
                                const IntegratorSettings& settings, const PoincareOptions& options = {}) {
  PoincareResult result;
  const auto invalid = [&](std::string message) { return detail::rejected(result, std::move(message)); };
  if (std::string m = detail::size_mismatch("initial state", x0.size(), sys.dimension()); !m.empty())
    return invalid(std::move(m));
  if constexpr (std::is_same_v<Section, Hyperplane>) {
    if (section.normal.size() != x0.size()) {
      return invalid("hyperplane normal size " + std::to_string(section.normal.size()) +
                     " differs from the system dimension " + std::to_string(x0.size()));
    }
  }
  if (std::string m = detail::scan_problem(options, t0); !m.empty()) return invalid(std::move(m));

  DenseIntegrator<S> integrator(sys, settings);
  integrator.initialize(x0, t0);
  detail::SectionScanner<S, Section> scanner(integrator, section, options.direction, options.progress);
  result.times.reserve(static_cast<std::size_t>(std::min(options.max_crossings, 100000L)));
  result.states.reserve(result.times.capacity());
  try {
    double t = t0;
    State x;
    long skipped = 0;
    bool reached_t_max = false;
    while (skipped < options.transient_crossings) {
      if (!scanner.next(options.t_max, false, t, x)) {
        reached_t_max = true;
        break;
      }
      ++skipped;
    }
    while (!reached_t_max && static_cast<long>(result.times.size()) < options.max_crossings) {
      if (!scanner.next(options.t_max, true, t, x)) {
        reached_t_max = true;
        break;
      }
      result.times.push_back(t);
      result.states.push_back(x);
    }
    detail::finish_scan(result, reached_t_max, options.t_max, integrator.current_time(), integrator.current_state(),
                        [&](double tau, State& out) { integrator.state_at(tau, out); });
  } catch (const IntegrationError& e) {
    detail::mark_integration_failed(result, e.what());
    result.final_time = e.time();
    result.final_state.resize(0);
  }
  result.work = integrator.counters();
  return result;
}

// Crossings of the system's own section, sys.section(x, t).
template <System S>
  requires HasSection<S>
PoincareResult poincare_section(const S& sys, const State& x0, double t0, SystemSection,
                                const IntegratorSettings& settings, const PoincareOptions& options = {}) {
  return poincare_section(sys, x0, t0, section_function(sys, system_section),
                          section_settings(sys, system_section, settings), options);
}
template <System S>
  requires HasSection<S>
PoincareResult poincare_section(const S& sys, const State& x0, double t0, const IntegratorSettings& settings,
                                const PoincareOptions& options = {}) {
  return poincare_section(sys, x0, t0, system_section, settings, options);
}

struct StroboscopicOptions {
  long count = 100;             // samples recorded
  long transient_periods = 0;   // periods integrated before the first recorded sample
};

// Stroboscopic map: samples at t_k = t0 + k·T for k = transient_periods + 1, ...,
// transient_periods + count (x0 itself, k = 0, is the seed and not recorded). t_k is
// computed as t0 + k·T, so no error accumulates in the sampling times.
template <System S>
PoincareResult stroboscopic_map(const S& sys, const State& x0, double t0, double period,
                                const IntegratorSettings& settings, const StroboscopicOptions& options = {}) {
  PoincareResult result;
  const auto invalid = [&](std::string message) { return detail::rejected(result, std::move(message)); };
  if (std::string m = detail::size_mismatch("initial state", x0.size(), sys.dimension()); !m.empty())
    return invalid(std::move(m));
  if (!(period > 0.0) || !std::isfinite(period)) return invalid(detail::describe("period", period, "(0, inf)"));
  if (options.count < 0) return invalid(detail::describe("count", options.count, "[0, inf)"));
  if (options.transient_periods < 0) {
    return invalid(detail::describe("transient_periods", options.transient_periods, "[0, inf)"));
  }

  DenseIntegrator<S> integrator(sys, settings);
  integrator.initialize(x0, t0);
  result.times.reserve(static_cast<std::size_t>(options.count));
  result.states.reserve(static_cast<std::size_t>(options.count));
  result.final_time = t0;
  result.final_state = x0;
  try {
    State x;
    for (long k = options.transient_periods + 1; k <= options.transient_periods + options.count; ++k) {
      const double t = t0 + static_cast<double>(k) * period;
      while (integrator.current_time() < t) integrator.step();
      integrator.state_at(t, x);
      result.times.push_back(t);
      result.states.push_back(x);
    }
    if (!result.times.empty()) {
      result.final_time = result.times.back();
      result.final_state = result.states.back();
    }
    result.message = "recorded " + std::to_string(result.times.size()) + " samples";
  } catch (const IntegrationError& e) {
    detail::mark_integration_failed(result, e.what());
    result.final_time = e.time();
    result.final_state.resize(0);
  }
  result.work = integrator.counters();
  return result;
}

}  // namespace tether::analysis
