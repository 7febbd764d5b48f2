// Four reduced-model points in the lanes of one integration (orbit_diagram_lanes.hpp) against
// the same points one at a time (orbit_diagram_point with DenseIntegrator's dopri5): the
// second method is the established path, and the lanes must reproduce it.
#include <catch2/catch.hpp>

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "../support/paper_model.hpp"
#include "tether/analysis/orbit_diagram.hpp"
#include "tether/analysis/orbit_diagram_lanes.hpp"
#include "tether/constants.hpp"
#include "tether/models/reduced_model.hpp"

using namespace tether;
using namespace tether::analysis;
using Catch::Matchers::Contains;

namespace {

using test::paper_model;

const auto pitch = [](const ReducedModel& m, const State& x, double t) -> Eigen::VectorXd {
  Eigen::VectorXd v(2);
  v << m.pitch(x, t), m.pitch_rate(x, t);
  return v;
};

IntegratorSettings fig14_settings() {  // the Fig. 14 case's tolerance
  IntegratorSettings s;
  s.rtol = s.atol = 1e-7;
  return s;
}

OrbitDiagramOptions options_for(const ReducedModel& m, long transient = 10, long samples = 20) {
  OrbitDiagramOptions o;
  o.transient_crossings = transient;
  o.samples = samples;
  o.max_duration = 1.5 * static_cast<double>(transient + samples + 2) * m.orbital_period();
  return o;
}

constexpr double theta0 = constants::pi / 150;

// The four models in the lanes, each with its own options; a null model leaves its lane unused.
template <class Stopped = bool (*)()>
std::array<OrbitDiagramPoint, lane_count> in_lanes(const std::array<const ReducedModel*, lane_count>& models,
                                                   const std::array<OrbitDiagramOptions, lane_count>& options,
                                                   const IntegratorSettings& settings = fig14_settings(),
                                                   Stopped stopped = [] { return false; },
                                                   std::array<State, lane_count> x0 = {}) {
  std::array<const ReducedModel*, lane_count> filled = models;
  std::array<double, lane_count> parameters{};
  for (int i = 0; i < lane_count; ++i) {
    if (!filled[i] || filled[i]->dimension() != ReducedModelLanes::dimension) filled[i] = models[0];
    if (!models[i]) continue;
    parameters[i] = models[i]->parameters().orbit.e;
    if (x0[i].size() == 0) x0[i] = models[i]->initial_state(theta0, 0.0);
  }
  std::array<IntegratorSettings, lane_count> lane_settings;
  lane_settings.fill(settings);
  return orbit_diagram_lanes(ReducedModelLanes(filled), models, parameters, x0, 0.0, pitch, lane_settings, options,
                             stopped);
}

OrbitDiagramPoint alone(const ReducedModel& m, const OrbitDiagramOptions& options,
                        const IntegratorSettings& settings = fig14_settings()) {
  return orbit_diagram_point(m, m.parameters().orbit.e, m.initial_state(theta0, 0.0), 0.0, pitch, settings, options);
}

bool same_bits(const OrbitDiagramPoint& a, const OrbitDiagramPoint& b) {
  const auto equal = [](const auto& x, const auto& y) {
    return x.size() == y.size() && (x.array() == y.array() || (x.array().isNaN() && y.array().isNaN())).all();
  };
  return a.status == b.status && a.message == b.message && a.recorded == b.recorded && equal(a.samples, b.samples) &&
         equal(a.times, b.times) && equal(a.final_state, b.final_state) && a.work.rhs_calls == b.work.rhs_calls &&
         a.work.accepted_steps == b.work.accepted_steps && a.work.rejected_steps == b.work.rejected_steps;
}

// The same outcome, and samples within `tolerance` (NaN where the other is NaN).
bool same_outcome(const OrbitDiagramPoint& a, const OrbitDiagramPoint& b, double tolerance) {
  if (a.status != b.status || a.message != b.message || a.recorded != b.recorded) return false;
  if (a.samples.rows() != b.samples.rows() || a.samples.cols() != b.samples.cols()) return false;
  const Eigen::ArrayXXd d = (a.samples - b.samples).array().abs();
  return ((d <= tolerance) || (a.samples.array().isNaN() && b.samples.array().isNaN())).all();
}

}  // namespace

TEST_CASE("orbit_diagram_lanes: each lane computes orbit_diagram_point's point", "[orbit_diagram][lanes]") {
  // The lanes run Odeint's dopri5 arithmetic, but the compiler fuses its multiplications and
  // additions differently in the two codes, so the two paths part at the rounding level (at
  // the 16th step of e = 0.2, by 1 ulp) and their step sequences then drift apart slightly.
  // On regular points that stays far below the tolerance's own error: 1.5e-7 rad at the
  // Fig. 14 case's 1e-7 against a 1e-11 reference (results/BENCHMARKS.md). Measured here over
  // 10 + 20 passages: at most 1.4e-10 in θ [rad] and θ̇ [rad/s], 1.4e-9 of the final state's
  // norm (about 1e4 m), and a few steps in 10^4.
  // A real difference (a wrong coefficient, the controller or the crossing rule) moves the
  // samples by the truncation error, 1e-8 or more.
  for (SpringLaw law : {SpringLaw::two_sided, SpringLaw::tension_only}) {
    const std::array<ReducedModel, lane_count> m{paper_model(0.05, law), paper_model(0.15, law),
                                                 paper_model(0.25, law), paper_model(0.3, law)};
    std::array<OrbitDiagramOptions, lane_count> options;
    for (int i = 0; i < lane_count; ++i) options[i] = options_for(m[i]);
    const auto lanes = in_lanes({&m[0], &m[1], &m[2], &m[3]}, options);
    for (int i = 0; i < lane_count; ++i) {
      const OrbitDiagramPoint one = alone(m[i], options[i]);
      INFO("e = " << m[i].parameters().orbit.e << ", spring law " << static_cast<int>(law));
      REQUIRE(lanes[i].status == Status::ok);
      INFO("max |difference| " << (lanes[i].samples - one.samples).cwiseAbs().maxCoeff());
      CHECK(same_outcome(lanes[i], one, 1e-9));
      const auto close = [](std::int64_t a, std::int64_t b) { return std::abs(a - b) <= 2e-3 * static_cast<double>(b); };
      CHECK(close(lanes[i].work.accepted_steps, one.work.accepted_steps));
      CHECK(close(lanes[i].work.rhs_calls, one.work.rhs_calls));
      CHECK((lanes[i].final_state - one.final_state).norm() < 1e-8 * one.final_state.norm());
    }
  }
}

TEST_CASE("orbit_diagram_lanes: a lane's point does not depend on the other lanes", "[orbit_diagram][lanes]") {
  const ReducedModel a = paper_model(0.2), b = paper_model(0.05), c = paper_model(0.3), d = paper_model(0.39);
  std::array<OrbitDiagramOptions, lane_count> options;
  options.fill(options_for(a));
  const auto first = in_lanes({&a, &b, &c, &d}, options);
  const auto last = in_lanes({&d, &c, nullptr, &a}, options);
  CHECK(same_bits(first[0], last[3]));
  CHECK(same_bits(first[3], last[0]));
  CHECK(last[2].status == Status::invalid_argument);  // the unused lane
  CHECK(last[2].message == "unused lane");
}

TEST_CASE("orbit_diagram_lanes: failures are orbit_diagram_point's", "[orbit_diagram][lanes]") {
  const ReducedModel m = paper_model(0.1), n = paper_model(0.2);
  SECTION("too short a max_duration, no samples, bad options") {
    std::array<OrbitDiagramOptions, lane_count> options{options_for(m), options_for(n, 0, 0), options_for(m),
                                                        options_for(n)};
    options[0].max_duration = 5.5 * m.orbital_period();  // 10 + 20 passages cannot fit
    options[2].samples = -1;
    options[3].max_duration = 0.0;
    const auto lanes = in_lanes({&m, &n, &m, &n}, options);
    CHECK(lanes[0].status == Status::not_converged);
    CHECK(lanes[2].status == Status::invalid_argument);
    CHECK(lanes[3].status == Status::invalid_argument);
    CHECK(same_outcome(lanes[0], alone(m, options[0]), 1e-9));
    CHECK(same_bits(lanes[1], alone(n, options[1])));  // no step at all: no RHS call either
    CHECK(same_outcome(lanes[2], alone(m, options[2]), 0.0));
    CHECK(same_outcome(lanes[3], alone(n, options[3]), 0.0));
    // Negative transients are refused as poincare_section refuses them.
    std::array<OrbitDiagramOptions, lane_count> negative;
    negative.fill(options_for(m));
    negative[1].transient_crossings = -1;
    const auto refused = in_lanes({&m, &m, nullptr, nullptr}, negative);
    CHECK(refused[1].status == Status::invalid_argument);
    CHECK(same_bits(refused[1], alone(m, negative[1])));
    CHECK(refused[0].status == Status::ok);
  }
  SECTION("a system of another dimension than the lanes'") {
    const ReducedModel circular = paper_model(0.0);
    std::array<OrbitDiagramOptions, lane_count> options;
    options.fill(options_for(m));
    const auto lanes = in_lanes({&m, &circular, nullptr, nullptr}, options);
    CHECK(lanes[1].status == Status::invalid_argument);
    CHECK_THAT(lanes[1].message, Contains("system dimension 4 differs from the lanes' 5"));
    CHECK(lanes[0].status == Status::ok);
  }
  SECTION("a state of the wrong size, a non-finite state") {
    std::array<OrbitDiagramOptions, lane_count> options;
    options.fill(options_for(m));
    State bad = m.initial_state(theta0, 0.0);
    bad[1] = std::numeric_limits<double>::quiet_NaN();
    const auto lanes = in_lanes({&m, &n, &m, &n}, options, fig14_settings(), [] { return false; },
                                {State::Zero(4), State(), bad, State()});
    CHECK(lanes[0].status == Status::invalid_argument);
    CHECK_THAT(lanes[0].message, Contains("initial state size 4"));
    CHECK(lanes[2].status == Status::integration_failed);
    const OrbitDiagramPoint one = orbit_diagram_point(m, 0.1, bad, 0.0, pitch, fig14_settings(), options[2]);
    CHECK(same_bits(lanes[2], one));  // it fails at its first step, before the paths part
    CHECK(same_outcome(lanes[1], alone(n, options[1]), 1e-9));  // the other lanes go on
    CHECK(same_outcome(lanes[3], alone(n, options[3]), 1e-9));
  }
  SECTION("the step budget") {
    std::array<OrbitDiagramOptions, lane_count> options;
    options.fill(options_for(m));
    IntegratorSettings few = fig14_settings();
    few.max_steps = 5000;
    const auto lanes = in_lanes({&m, nullptr, nullptr, nullptr}, options, few);
    CHECK(lanes[0].status == Status::integration_failed);
    CHECK_THAT(lanes[0].message, Contains("step budget exhausted"));
    const OrbitDiagramPoint one = alone(m, options[0], few);
    // The budget ends both after 5000 steps, at times 5e-4 apart (the step sequences drift by
    // a few steps in 10^4, as above), so the messages differ in the time only.
    const auto cause = [](const std::string& text) { return text.substr(text.find(" s: ")); };
    CHECK(one.status == Status::integration_failed);
    CHECK(cause(lanes[0].message) == cause(one.message));
    CHECK(lanes[0].work.accepted_steps == one.work.accepted_steps);
  }
  SECTION("an interruption fails the points still running") {
    std::array<OrbitDiagramOptions, lane_count> options;
    options.fill(options_for(m));
    int asked = 0;
    const auto lanes = in_lanes({&m, &n, nullptr, nullptr}, options, fig14_settings(), [&] { return ++asked > 100; });
    for (int i = 0; i < 2; ++i) {
      CHECK(lanes[i].status == Status::integration_failed);
      CHECK_THAT(lanes[i].message, Contains("interrupted by a signal"));
    }
  }
  SECTION("another stepper is refused") {
    std::array<OrbitDiagramOptions, lane_count> options;
    options.fill(options_for(m));
    IntegratorSettings other = fig14_settings();
    other.stepper = StepperKind::dop853;
    CHECK_THROWS_AS(in_lanes({&m, nullptr, nullptr, nullptr}, options, other), std::invalid_argument);
  }
}
