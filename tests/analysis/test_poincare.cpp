// Event-located Poincaré sections and the stroboscopic map.
#include <catch2/catch.hpp>

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <numbers>

#include "tether/analysis/poincare.hpp"
#include "tether/analysis/test_systems.hpp"
#include "tether/case.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/models/rigid_dumbbell.hpp"

using namespace tether;
using namespace tether::analysis;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

IntegratorSettings tight() {
  IntegratorSettings s;
  s.rtol = 1e-12;
  s.atol = 1e-12;
  return s;
}

// x' = 1 until t = 2, then NaN: an integration that must fail.
struct NanAfterTwo {
  Eigen::Index dimension() const { return 1; }
  void operator()(const State& /*x*/, State& dxdt, double t) const {
    dxdt[0] = t < 2.0 ? 1.0 : std::numeric_limits<double>::quiet_NaN();
  }
};

const double pi = std::numbers::pi;

}  // namespace

TEST_CASE("harmonic oscillator: crossing times of x = 0 are (k + 1/2) pi / omega", "[poincare]") {
  // x(t) = cos(ω t). The oracle is analytic; the tolerance 1e-8 allows the global error of
  // a 1e-12-tolerance integration over ~10 periods (~1e-11) with a wide margin, while
  // "nearest accepted step" (steps ~0.05 here) would be off by ~1e-2.
  const HarmonicOscillator osc{2.0};
  const State x0 = (State(2) << 1.0, 0.0).finished();
  const Hyperplane plane{(State(2) << 1.0, 0.0).finished(), 0.0};
  PoincareOptions options;
  options.direction = Direction::both;
  options.max_crossings = 40;
  const PoincareResult r = poincare_section(osc, x0, 0.0, plane, tight(), options);
  REQUIRE(r.status == Status::ok);
  REQUIRE(r.times.size() == 40);
  for (std::size_t k = 0; k < r.times.size(); ++k) {
    CHECK_THAT(r.times[k], WithinAbs((static_cast<double>(k) + 0.5) * pi / osc.omega, 1e-8));
    CHECK(std::abs(r.states[k][0]) < 1e-9);                            // on the plane
    CHECK_THAT(osc.energy(r.states[k]), WithinRel(osc.energy(x0), 1e-9));  // invariant
  }
  CHECK(r.final_time == r.times.back());
}

TEST_CASE("a scan that starts on the section does not report the start as a crossing", "[poincare]") {
  // A continuation restarts from a located crossing, where g is zero only to rounding and
  // may be slightly negative. Oracle: x = sin t, so with x0 = −1e-17 (x = 0 to rounding) the
  // first upward crossing after the start is the next one, at t = 2π, not t = 1e-17.
  const HarmonicOscillator osc{1.0};
  const Hyperplane plane{(State(2) << 1.0, 0.0).finished(), 0.0};
  PoincareOptions options;
  options.max_crossings = 2;
  for (const long transients : {0L, 1L}) {
    options.transient_crossings = transients;
    const State x0 = (State(2) << -1e-17, 1.0).finished();
    const PoincareResult r = poincare_section(osc, x0, 0.0, plane, tight(), options);
    REQUIRE(r.times.size() == 2);
    CHECK_THAT(r.times[0], WithinAbs(2.0 * pi * static_cast<double>(1 + transients), 1e-8));
  }
}

TEST_CASE("direction filtering: upward and downward crossings alternate", "[poincare]") {
  // cos(ω t) crosses zero downward at k even and upward at k odd.
  const HarmonicOscillator osc{2.0};
  const State x0 = (State(2) << 1.0, 0.0).finished();
  const Hyperplane plane{(State(2) << 1.0, 0.0).finished(), 0.0};
  PoincareOptions options;
  options.max_crossings = 10;
  options.direction = Direction::upward;
  const PoincareResult up = poincare_section(osc, x0, 0.0, plane, tight(), options);
  options.direction = Direction::downward;
  const PoincareResult down = poincare_section(osc, x0, 0.0, plane, tight(), options);
  REQUIRE(up.times.size() == 10);
  REQUIRE(down.times.size() == 10);
  for (std::size_t i = 0; i < 10; ++i) {
    CHECK_THAT(up.times[i], WithinAbs((2.0 * static_cast<double>(i) + 1.5) * pi / osc.omega, 1e-8));
    CHECK_THAT(down.times[i], WithinAbs((2.0 * static_cast<double>(i) + 0.5) * pi / osc.omega, 1e-8));
    CHECK(up.states[i][1] > 0.0);
    CHECK(down.states[i][1] < 0.0);
  }
}

TEST_CASE("the system's own section (HasSection) is used when no section is given", "[poincare]") {
  // HarmonicOscillator::section is x, upward: the same events as the upward hyperplane.
  const HarmonicOscillator osc{3.0};
  const State x0 = (State(2) << 0.5, 0.0).finished();
  PoincareOptions options;
  options.max_crossings = 8;
  const PoincareResult r = poincare_section(osc, x0, 0.0, tight(), options);
  REQUIRE(r.status == Status::ok);
  REQUIRE(r.times.size() == 8);
  for (std::size_t i = 0; i < 8; ++i) {
    CHECK_THAT(r.times[i], WithinAbs((2.0 * static_cast<double>(i) + 1.5) * pi / osc.omega, 1e-8));
  }
}

TEST_CASE("Lorenz crossings of z = 27 lie on the plane and go the requested way", "[poincare]") {
  // Oracle: the defining property of a located event, |n·x − c| = 0, to 1e-9 relative
  // (the root is refined to machine precision in t, so the residual is |z'|·O(ε t)).
  const Lorenz lorenz;
  const State x0 = (State(3) << 1.0, 1.0, 20.0).finished();
  const Hyperplane plane{(State(3) << 0.0, 0.0, 1.0).finished(), 27.0};
  IntegratorSettings settings;
  settings.rtol = 1e-10;
  settings.atol = 1e-10;
  for (const Direction direction : {Direction::upward, Direction::downward, Direction::both}) {
    PoincareOptions options;
    options.direction = direction;
    options.max_crossings = 200;
    const PoincareResult r = poincare_section(lorenz, x0, 0.0, plane, settings, options);
    REQUIRE(r.status == Status::ok);
    REQUIRE(r.times.size() == 200);
    State f(3);
    double previous_sign = 0.0;
    for (std::size_t i = 0; i < r.times.size(); ++i) {
      CHECK(std::abs(plane(r.states[i], r.times[i])) <= 1e-9 * plane.offset);
      lorenz(r.states[i], f, r.times[i]);
      const double sign = f[2] > 0.0 ? 1.0 : -1.0;
      if (direction == Direction::upward) CHECK(sign > 0.0);
      if (direction == Direction::downward) CHECK(sign < 0.0);
      if (direction == Direction::both && i > 0) CHECK(sign == -previous_sign);  // a smooth curve alternates
      previous_sign = sign;
      if (i > 0) CHECK(r.times[i] > r.times[i - 1]);
    }
  }
}

TEST_CASE("transient crossings, max_crossings and t_max", "[poincare]") {
  const HarmonicOscillator osc{2.0};
  const State x0 = (State(2) << 1.0, 0.0).finished();
  const Hyperplane plane{(State(2) << 1.0, 0.0).finished(), 0.0};
  PoincareOptions options;
  options.direction = Direction::both;

  SECTION("the first crossings are skipped") {
    options.transient_crossings = 3;
    options.max_crossings = 4;
    const PoincareResult r = poincare_section(osc, x0, 0.0, plane, tight(), options);
    REQUIRE(r.times.size() == 4);
    for (std::size_t i = 0; i < 4; ++i) {
      CHECK_THAT(r.times[i], WithinAbs((static_cast<double>(i) + 3.5) * pi / osc.omega, 1e-8));
    }
  }
  SECTION("t_max stops the scan and the final state is the trajectory at t_max") {
    options.t_max = 5.0;  // crossings at 0.785, 2.356, 3.927 before it; the next is 5.498
    const PoincareResult r = poincare_section(osc, x0, 0.0, plane, tight(), options);
    CHECK(r.status == Status::ok);
    CHECK(r.times.size() == 3);
    CHECK(r.final_time == 5.0);
    CHECK_THAT(r.final_state[0], WithinAbs(std::cos(10.0), 1e-9));
    CHECK_THAT(r.final_state[1], WithinAbs(-2.0 * std::sin(10.0), 1e-9));
    CHECK_THAT(r.message, Contains("t_max reached after 3"));
  }
  SECTION("invalid options are rejected with the key, the value and the range") {
    options.max_crossings = -1;
    const PoincareResult r = poincare_section(osc, x0, 0.0, plane, tight(), options);
    CHECK(r.status == Status::invalid_argument);
    CHECK(r.message == "max_crossings = -1 is outside [0, inf)");
    const Hyperplane wrong{(State(3) << 1.0, 0.0, 0.0).finished(), 0.0};
    options.max_crossings = 1;
    const PoincareResult w = poincare_section(osc, x0, 0.0, wrong, tight(), options);
    CHECK(w.status == Status::invalid_argument);
    CHECK(w.message == "hyperplane normal size 3 differs from the system dimension 2");
  }
}

TEST_CASE("an integration failure is reported, with the crossings found before it", "[poincare]") {
  const NanAfterTwo sys;
  const State x0 = State::Constant(1, 0.0);
  const Hyperplane plane{State::Constant(1, 1.0), 0.5};  // crossed at t = 0.5
  PoincareOptions options;
  options.max_crossings = 5;
  const PoincareResult r = poincare_section(sys, x0, 0.0, plane, tight(), options);
  CHECK(r.status == Status::integration_failed);
  CHECK_THAT(r.message, Contains("non-finite"));
  REQUIRE(r.times.size() == 1);
  CHECK_THAT(r.times[0], WithinAbs(0.5, 1e-12));
}

TEST_CASE("stroboscopic map of a harmonic oscillator at its period is the identity", "[poincare]") {
  // Oracle: x(t0 + kT) = x(t0) for T = 2π/ω; times are t0 + kT exactly by construction.
  const HarmonicOscillator osc{1.5};
  const State x0 = (State(2) << 0.3, -0.8).finished();
  const double period = 2.0 * pi / osc.omega;
  StroboscopicOptions options;
  options.count = 10;
  options.transient_periods = 2;
  const PoincareResult r = stroboscopic_map(osc, x0, 1.0, period, tight(), options);
  REQUIRE(r.status == Status::ok);
  REQUIRE(r.times.size() == 10);
  for (std::size_t i = 0; i < 10; ++i) {
    CHECK(r.times[i] == 1.0 + static_cast<double>(i + 3) * period);
    CHECK((r.states[i] - x0).norm() < 1e-9);
  }
  CHECK(stroboscopic_map(osc, x0, 0.0, -1.0, tight(), options).message == "period = -1 is outside (0, inf)");
}

TEST_CASE("the reduced model's perigee passages are not stepped over by an L-stable method at rest",
          "[poincare][rodas]") {
  // At the circular orbit's equilibrium nothing moves in the orbital frame, the error
  // estimate is ~0, and RODAS (L-stable, so no stability bound) grew its step to whole orbits:
  // `tether poincare --model.type=reduced --integrator.stepper=rodas --analysis.samples=2`
  // reported the passages of orbits 1 and 4 as the first two; without the bound this scan finds
  // none of its 4 in 6 T. Oracle: the section is sin(n t) on a circular orbit, so the k-th
  // passage is at k T, to Brent's tolerance (4 eps t, 1e-11 s here).
  Case c;
  const ReducedModel m = ReducedModel::from_case(c);
  const double period = m.orbital_period();
  IntegratorSettings s;
  s.stepper = StepperKind::rodas;
  s.rtol = s.atol = 1e-6;
  PoincareOptions o;
  o.max_crossings = 4;
  o.t_max = 6.0 * period;
  const PoincareResult r = poincare_section(m, m.initial_state(0.0, 0.0), 0.0, s, o);
  REQUIRE(r.status == Status::ok);
  REQUIRE(r.times.size() == 4);
  for (std::size_t k = 0; k < 4; ++k) CHECK_THAT(r.times[k], WithinAbs(static_cast<double>(k + 1) * period, 1e-9));
}

TEST_CASE("section_settings bounds max_step by a model's own section step limit, and only then", "[poincare]") {
  Case c;
  set_case_value(c, "model.nodes", "5");
  set_case_value(c, "orbit.eccentricity", "0.3");
  const auto check = [](const auto& model) {
    const double limit = model.section_step_limit();
    CHECK(limit > 1000.0);  // a quarter turn of the paper's orbits: 1373 s at e = 0, 1160 s at e = 0.4
    IntegratorSettings s;
    CHECK(section_settings(model, system_section, s).max_step == limit);  // 0: unbounded before
    s.max_step = 0.5 * limit;
    CHECK(section_settings(model, system_section, s).max_step == 0.5 * limit);  // the user's, shorter
    s.max_step = 2.0 * limit;
    CHECK(section_settings(model, system_section, s).max_step == limit);
    const Hyperplane plane{State::Unit(model.dimension(), 0), 0.0};
    CHECK(section_settings(model, plane, s).max_step == 2.0 * limit);  // not the model's section
  };
  check(ReducedModel::from_case(c));
  check(FullModel::from_case(c));
  check(RigidDumbbell::from_case(c));
}
