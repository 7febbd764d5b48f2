// Orbit (bifurcation) diagram: known steady states, failure isolation, continuation.
#include <catch2/catch.hpp>

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "tether/analysis/orbit_diagram.hpp"
#include "tether/analysis/test_systems.hpp"

using namespace tether;
using namespace tether::analysis;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;

namespace {

IntegratorSettings tight() {
  IntegratorSettings s;
  s.rtol = 1e-11;
  s.atol = 1e-11;
  return s;
}

// The forced oscillator with drive frequency p, optionally poisoned: its RHS turns NaN
// after t = 10 (a model that fails at one grid value). Negative p is rejected at
// construction, like a model validating its parameters.
struct MaybeNan {
  ForcedOscillator base;
  bool poisoned = false;

  explicit MaybeNan(double p, bool poison = false) : base{1.0, 0.1, 1.0, p}, poisoned(poison) {
    if (p <= 0.0) throw std::invalid_argument("drive_frequency = " + std::to_string(p) + " is outside (0, inf)");
  }
  Eigen::Index dimension() const { return 2; }
  void operator()(const State& x, State& dxdt, double t) const {
    base(x, dxdt, t);
    if (poisoned && t > 10.0) dxdt[1] = std::numeric_limits<double>::quiet_NaN();
  }
  double section(const State& x, double t) const { return base.section(x, t); }
};

// Observable: position and velocity (the analogue of pitch and pitch rate).
const auto position_velocity = [](const auto& /*sys*/, const State& x, double /*t*/) -> Eigen::VectorXd { return x; };

const State rest = State::Zero(2);

}  // namespace

TEST_CASE("forced damped oscillator: samples converge to the analytic steady state", "[orbit_diagram]") {
  // The section sin(Ω t) is crossed upward at t = 2πk/Ω, so the samples are the
  // stroboscopic map, whose fixed point is the steady state at phase 0:
  // (X cos φ, X Ω sin φ). The transient decays like e^{−ζ ω0 t}; 80 periods of Ω ≤ 2 last
  // t ≥ 251, i.e. a residue ≤ e^{−25} ≈ 1e-11, and the 1e-11 integration tolerance keeps the
  // global error well below the 1e-8 check.
  const std::vector<double> grid{0.5, 0.9, 1.3, 2.0};
  OrbitDiagramOptions options;
  options.transient_crossings = 80;
  options.samples = 5;
  const auto make = [](double p) { return ForcedOscillator{1.0, 0.1, 1.0, p}; };
  const OrbitDiagramResult r = orbit_diagram(grid, make, rest, 0.0, position_velocity, tight(), options);
  REQUIRE(r.status == Status::ok);
  REQUIRE(r.failed == 0);
  REQUIRE(r.points.size() == grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const OrbitDiagramPoint& point = r.points[i];
    const State expected = make(grid[i]).steady_state(0.0);
    INFO("Omega = " << grid[i]);
    CHECK(point.status == Status::ok);
    CHECK(point.parameter == grid[i]);
    REQUIRE(point.samples.rows() == 5);
    REQUIRE(point.samples.cols() == 2);
    for (Eigen::Index k = 0; k < 5; ++k) {
      CHECK_THAT(point.samples(k, 0), WithinAbs(expected[0], 1e-8));
      CHECK_THAT(point.samples(k, 1), WithinAbs(expected[1], 1e-8));
      const double period_index = point.times[k] * grid[i] / (2.0 * std::numbers::pi);
      CHECK_THAT(period_index, WithinAbs(81.0 + static_cast<double>(k), 1e-9));
    }
  }
}

TEST_CASE("a failing grid point is recorded and the sweep goes on", "[orbit_diagram]") {
  const std::vector<double> grid{0.5, 1.3, 2.0, -1.0, 0.9};
  OrbitDiagramOptions options;
  options.transient_crossings = 20;
  options.samples = 4;
  const auto make = [](double p) { return MaybeNan(p, p == 1.3); };

  for (const InitialStatePolicy policy : {InitialStatePolicy::fixed, InitialStatePolicy::continuation}) {
    options.initial_state = policy;
    const OrbitDiagramResult r = orbit_diagram(grid, make, rest, 0.0, position_velocity, tight(), options);
    REQUIRE(r.points.size() == grid.size());
    CHECK(r.failed == 2);
    CHECK(r.status == Status::integration_failed);  // the first failure's status

    const OrbitDiagramPoint& nan_point = r.points[1];
    CHECK(nan_point.status == Status::integration_failed);
    CHECK_THAT(nan_point.message, Contains("non-finite"));
    CHECK(nan_point.samples.rows() == 4);
    CHECK(nan_point.samples.array().isNaN().all());  // failed during the transient: all padding

    const OrbitDiagramPoint& rejected = r.points[3];
    CHECK(rejected.status == Status::invalid_argument);
    CHECK_THAT(rejected.message, Contains("drive_frequency = -1.000000 is outside (0, inf)"));
    CHECK(rejected.samples.rows() == 4);  // NaN-padded to the common shape
    CHECK(rejected.samples.cols() == 2);
    CHECK(rejected.samples.array().isNaN().all());

    for (const std::size_t i : {0u, 2u, 4u}) {
      CHECK(r.points[i].status == Status::ok);
      CHECK(r.points[i].samples.allFinite());
    }
    // After a failure, continuation falls back to the fixed seed.
    CHECK(r.points[2].initial_state == rest);
    CHECK(r.points[2].initial_time == 0.0);
    CHECK(r.points[4].initial_state == rest);
  }
}

TEST_CASE("continuation seeds each point with the previous point's final state", "[orbit_diagram]") {
  // Oracle: a second method. Three continuation points of 10 samples at the same
  // parameter, with no transient, must reproduce samples 1-30 of one uninterrupted run:
  // each restart begins on the section at the previous last crossing. Restarting the
  // integrator changes the step sequence, so agreement is to the integration accuracy
  // (1e-11 tolerance, errors damped by ζ): 1e-9.
  const auto make = [](double p) { return ForcedOscillator{1.0, 0.1, 1.0, p}; };
  const State x0 = (State(2) << 1.0, 0.0).finished();
  OrbitDiagramOptions options;
  options.transient_crossings = 0;
  options.samples = 10;
  options.initial_state = InitialStatePolicy::continuation;
  const OrbitDiagramResult r = orbit_diagram({1.1, 1.1, 1.1}, make, x0, 0.0, position_velocity, tight(), options);
  REQUIRE(r.status == Status::ok);

  OrbitDiagramOptions single = options;
  single.samples = 30;
  single.initial_state = InitialStatePolicy::fixed;
  const OrbitDiagramPoint reference = orbit_diagram_point(make(1.1), 1.1, x0, 0.0, position_velocity, tight(), single);
  REQUIRE(reference.status == Status::ok);

  CHECK(r.points[0].initial_state == x0);
  for (std::size_t i = 1; i < 3; ++i) {
    CHECK(r.points[i].initial_state == r.points[i - 1].final_state);
    CHECK(r.points[i].initial_time == r.points[i - 1].final_time);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    for (Eigen::Index k = 0; k < 10; ++k) {
      const Eigen::Index j = 10 * static_cast<Eigen::Index>(i) + k;
      CHECK_THAT(r.points[i].samples(k, 0), WithinAbs(reference.samples(j, 0), 1e-9));
      CHECK_THAT(r.points[i].samples(k, 1), WithinAbs(reference.samples(j, 1), 1e-9));
      CHECK_THAT(r.points[i].times[k], WithinAbs(reference.times[j], 1e-9));
    }
  }
  // The fixed policy, by contrast, restarts every point from x0: identical points.
  options.initial_state = InitialStatePolicy::fixed;
  const OrbitDiagramResult f = orbit_diagram({1.1, 1.1}, make, x0, 0.0, position_velocity, tight(), options);
  CHECK(f.points[1].samples == f.points[0].samples);
}

TEST_CASE("too few crossings within max_duration: not_converged with NaN padding", "[orbit_diagram]") {
  OrbitDiagramOptions options;
  options.transient_crossings = 2;
  options.samples = 5;
  options.max_duration = 30.0;  // Ω = 1: crossings at 2πk, so 4 in 30 time units: 2 transient + 2 samples
  const OrbitDiagramPoint p =
      orbit_diagram_point(ForcedOscillator{1.0, 0.1, 1.0, 1.0}, 1.0, rest, 0.0, position_velocity, tight(), options);
  CHECK(p.status == Status::not_converged);
  CHECK(p.recorded == 2);
  CHECK_THAT(p.message, Contains("only 2 of 5 samples"));
  CHECK(p.samples.topRows(2).allFinite());
  CHECK(p.samples.bottomRows(3).array().isNaN().all());
  CHECK(p.times.tail(3).array().isNaN().all());
  CHECK(p.final_state.size() == 0);
}

TEST_CASE("the section argument: system_section, a hyperplane and a callable", "[orbit_diagram]") {
  // Harmonic oscillators x'' = −ω² x from (1, 0): amplitude 1 whatever ω. Oracles: the
  // hyperplane x = 0 is the system's own section (the same bits); upward crossings of v = 0 are
  // the turning points x = −1; a callable in t samples the stroboscopic map x = cos(ω t_k).
  const std::vector<double> grid{0.5, 1.0, 2.0};
  const auto make = [](double w) { return HarmonicOscillator{w}; };
  const State start = (State(2) << 1.0, 0.0).finished();
  OrbitDiagramOptions options;
  options.transient_crossings = 2;
  options.samples = 3;
  const OrbitDiagramResult own = orbit_diagram(grid, make, start, 0.0, position_velocity, tight(), options);
  const OrbitDiagramResult named = orbit_diagram(grid, make, start, 0.0, system_section, position_velocity, tight(), options);
  const OrbitDiagramResult plane =
      orbit_diagram(grid, make, start, 0.0, Hyperplane{(State(2) << 1.0, 0.0).finished(), 0.0}, position_velocity, tight(), options);
  const OrbitDiagramResult turning =
      orbit_diagram(grid, make, start, 0.0, Hyperplane{(State(2) << 0.0, 1.0).finished(), 0.0}, position_velocity, tight(), options);
  const auto every_3s = [](const State&, double t) { return std::sin(2.0 * std::numbers::pi * t / 3.0); };
  const OrbitDiagramResult clock = orbit_diagram(grid, make, start, 0.0, every_3s, position_velocity, tight(), options);
  for (const OrbitDiagramResult* r : {&own, &named, &plane, &turning, &clock}) {
    INFO(r->message);
    REQUIRE(r->status == Status::ok);
  }
  for (std::size_t i = 0; i < grid.size(); ++i) {
    INFO("omega = " << grid[i]);
    CHECK(named.points[i].samples == own.points[i].samples);
    CHECK(plane.points[i].samples == own.points[i].samples);
    CHECK(plane.points[i].times == own.points[i].times);
    for (Eigen::Index k = 0; k < 3; ++k) {
      CHECK_THAT(own.points[i].samples(k, 0), WithinAbs(0.0, 1e-9));
      CHECK_THAT(turning.points[i].samples(k, 0), WithinAbs(-1.0, 1e-9));
      CHECK_THAT(turning.points[i].samples(k, 1), WithinAbs(0.0, 1e-9));
      const double t = clock.points[i].times[k];
      CHECK_THAT(t, WithinAbs(3.0 * static_cast<double>(k + 3), 1e-9));
      CHECK_THAT(clock.points[i].samples(k, 0), WithinAbs(std::cos(grid[i] * t), 1e-9));
    }
  }
}
