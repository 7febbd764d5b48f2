// The space environment inside the full lumped-mass model: invariants, the re-entry stop,
// and the paper's Figs. 12-13 amplitudes (physics.md §8).
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <string>

#include "tether/constants.hpp"
#include "tether/environment/gravity.hpp"
#include "tether/integrator.hpp"
#include "tether/models/full_model.hpp"
#include "tether/settings.hpp"

using namespace tether;

namespace {

struct Amplitudes {
  double lateral, longitudinal;
};

// Max |lateral| and max |longitudinal| of S over the run (the paper quotes amplitudes from
// the same start: the ideal relative equilibrium, then one perturbation switched on).
Amplitudes amplitudes(const Case& c) {
  const FullModel model = FullModel::from_case(c);
  Amplitudes a{0.0, 0.0};
  integrate_observed(model, model.initial_state(0.0, 0.0), 0.0, c.output.duration, 2.0, integrator_settings(c),
                     [&](double t, const State& x) {
                       a.lateral = std::max(a.lateral, std::abs(model.lateral(x, t)));
                       a.longitudinal = std::max(a.longitudinal, std::abs(model.longitudinal(x, t)));
                       return true;
                     });
  return a;
}

}  // namespace

TEST_CASE("combined gravity kernel equals point mass plus J2", "[environment][gravity]") {
  const Vec3 k(0.0, std::sin(0.26), std::cos(0.26));
  for (const Vec3& r : {Vec3(6.7e6, 1e5, -3e5), Vec3(-2e6, 4e6, 5e6), Vec3(0, 0, 7e6)}) {
    const Vec3 both = environment::gravity_acceleration(r, 1.0 / r.norm(), constants::mu_earth,
                                                        constants::earth_radius, constants::j2, k, true);
    const Vec3 sum = environment::point_mass_acceleration(r, constants::mu_earth) +
                     environment::j2_acceleration(r, constants::mu_earth, constants::earth_radius, constants::j2, k);
    CHECK((both - sum).norm() < 1e-15 * sum.norm() * 4);  // a few ulps: the same formula, reassociated
  }
}

TEST_CASE("with J2 the full model still conserves energy", "[environment][invariant]") {
  Case c;
  c.environment.j2 = true;
  c.tether.damping = 0.0;
  c.initial.pitch_rate = 5e-4;
  c.integrator.rtol = c.integrator.atol = 1e-12;
  const FullModel model = FullModel::from_case(c);
  const State x0 = model.initial_state(0.0, c.initial.pitch_rate);
  const State x1 = integrate_observed(model, x0, 0.0, 10980.0, 10980.0, integrator_settings(c),
                                      [](double, const State&) { return true; });
  const auto e0 = model.energy(x0), e1 = model.energy(x1);
  // Same floor and tolerance as the ideal model's invariant test (tests/core): 1e-12 |E|.
  const double change = (e1.orbit - e0.orbit) + (e1.internal - e0.internal);
  INFO("ΔE = " << change << " J of " << std::abs(e0.orbit + e0.internal));
  CHECK(std::abs(change) < 1e-12 * std::abs(e0.orbit + e0.internal));
}

TEST_CASE("a node below 100 km stops the run with a clear message", "[environment][drag]") {
  Case c;
  c.environment.drag = true;
  c.orbit.perigee_altitude = 150e3;
  const FullModel model = FullModel::from_case(c);
  State x = model.initial_state(0.0, 0.0);
  // Send the whole system down at 1 km/s: the tether's far end (10 km below M) crosses 100 km first.
  const Vec3 down = -model.mother_position(x).normalized();
  x.segment<3>(model.velocity_index(0)) += 1000.0 * down;
  try {
    integrate_observed(model, x, 0.0, 200.0, 1.0, integrator_settings(c), [](double, const State&) { return true; });
    FAIL("expected the run to stop");
  } catch (const IntegrationError& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(what.find("below the 100 km floor") != std::string::npos);
    CHECK(what.find("node 21") != std::string::npos);  // S, the lowest node
    CHECK(e.time() == Approx(40.0).margin(2.0));        // (150 − 10 − 100) km at 1 km/s
  }
}

TEST_CASE("Figs. 12-13: each perturbation alone, against the paper", "[environment][paper]") {
  // Paper §4.2: lateral amplitudes of S 17.09 (J2), 2.07 (drag), 0.20 (solar pressure) and
  // 36.58 m (heating). Table 1 is lost (physics.md §5), so the target is a factor of 2 and
  // the ordering; results/REPRODUCTION.md records the measured values and the reasons.
  const std::map<std::string, double> paper{
      {"j2", 17.09}, {"drag", 2.07}, {"solar_pressure", 0.20}, {"heating", 36.58}};
  std::map<std::string, Amplitudes> ours;
  for (const auto& [name, target] : paper) {
    Case c;
    set_case_value(c, "environment." + name, "true");
    c.output.duration = 10980.0;  // two orbits, the paper's span for Figs. 3-13
    ours[name] = amplitudes(c);
    INFO(name << ": lateral " << ours[name].lateral << " m (paper " << target << " m), longitudinal "
              << ours[name].longitudinal << " m");
    CHECK(ours[name].lateral > target / 2);
    CHECK(ours[name].lateral < target * 2);
  }
  CHECK(ours["heating"].lateral > ours["j2"].lateral);
  CHECK(ours["j2"].lateral > ours["drag"].lateral);
  CHECK(ours["drag"].lateral > ours["solar_pressure"].lateral);
}
