// Kepler utilities against closed forms: vis-viva, angular momentum, Kepler's equation.
#include <catch2/catch.hpp>
#include <cmath>

#include "tether/constants.hpp"
#include "tether/kepler.hpp"

using namespace tether;
using Catch::Matchers::WithinRel;
using Catch::Matchers::WithinAbs;

TEST_CASE("Kepler state satisfies vis-viva and h = sqrt(mu p)", "[kepler]") {
  const double mu = constants::mu_earth;
  for (double e : {0.0, 0.1, 0.3625, 0.9}) {
    const auto orbit = KeplerOrbit::from_perigee(mu, constants::earth_radius + 350e3, e, constants::pi / 2);
    const double a = orbit.p / (1 - e * e);
    for (double nu : {0.0, 0.7, 2.0, 3.1, 5.5}) {
      const auto s = orbit.state(nu);
      CHECK_THAT(s.position.norm(), WithinRel(orbit.radius(nu), 1e-14));
      CHECK_THAT(s.velocity.squaredNorm(), WithinRel(mu * (2 / s.position.norm() - 1 / a), 1e-13));
      CHECK_THAT(s.position.cross(s.velocity).z(), WithinRel(std::sqrt(mu * orbit.p), 1e-13));
      // ν̇ = h / r²
      CHECK_THAT(orbit.nu_dot(nu), WithinRel(std::sqrt(mu * orbit.p) / std::pow(orbit.radius(nu), 2), 1e-13));
    }
  }
}

TEST_CASE("perigee state matches physics.md §2", "[kepler]") {
  const double rp = constants::earth_radius + 350e3;
  const auto orbit = KeplerOrbit::from_perigee(constants::mu_earth, rp, 0.2, constants::pi / 2);
  const auto s = orbit.state(0.0);
  CHECK_THAT(s.position.x(), WithinAbs(0.0, 1e-6));
  CHECK_THAT(s.position.y(), WithinRel(rp, 1e-15));
  CHECK_THAT(s.velocity.x(), WithinRel(-std::sqrt(constants::mu_earth * 1.2 / rp), 1e-14));
  CHECK_THAT(s.velocity.y(), WithinAbs(0.0, 1e-9));
}

TEST_CASE("nu_ddot is the derivative of nu_dot along the orbit", "[kepler]") {
  const auto orbit = KeplerOrbit::from_perigee(constants::mu_earth, 6.728e6, 0.3, 0.0);
  for (double nu : {0.3, 1.5, 4.0}) {
    const double h = 1e-5;
    const double dnudot_dnu = (orbit.nu_dot(nu + h) - orbit.nu_dot(nu - h)) / (2 * h);
    CHECK_THAT(orbit.nu_ddot(nu), WithinRel(dnudot_dnu * orbit.nu_dot(nu), 1e-8));
  }
}

TEST_CASE("AnomalyRates folds the constants without changing r, nu_dot, nu_ddot or mu/r^2", "[kepler]") {
  const double mu = constants::mu_earth;
  for (double e : {0.0, 0.1, 0.3625, 0.9}) {
    const auto orbit = KeplerOrbit::from_perigee(mu, constants::earth_radius + 350e3, e, 0.0);
    const AnomalyRates rates(orbit);
    for (double nu : {0.0, 0.7, 2.0, 3.1, 5.5, 940.0}) {
      const AnomalyRates::Values v = rates(nu);
      // a few roundings apart: the folded constants are rounded once, the direct forms per call
      CHECK_THAT(v.radius, WithinRel(orbit.radius(nu), 4e-16));
      CHECK_THAT(v.nu_dot, WithinRel(orbit.nu_dot(nu), 1e-15));
      CHECK_THAT(v.nu_ddot, WithinAbs(orbit.nu_ddot(nu), 1e-15 * std::abs(orbit.nu_dot(nu) * orbit.nu_dot(nu))));
      CHECK_THAT(v.mu_over_r2, WithinRel(mu / (orbit.radius(nu) * orbit.radius(nu)), 1e-15));
    }
  }
}

TEST_CASE("Kepler's equation is solved to machine precision", "[kepler]") {
  for (double e : {0.0, 0.01, 0.5, 0.95, 0.999}) {
    for (double M : {0.0, 0.1, 1.0, 3.0, 3.14159, 6.0}) {
      const double E = solve_kepler(M, e);
      CHECK_THAT(E - e * std::sin(E), WithinAbs(M, 1e-14));
    }
  }
  CHECK_THROWS_AS(solve_kepler(1.0, 1.0), std::invalid_argument);
}

TEST_CASE("true anomaly advances by one period and round-trips through E", "[kepler]") {
  const auto orbit = KeplerOrbit::from_perigee(constants::mu_earth, 6.728e6, 0.3625, constants::pi / 2);
  CHECK_THAT(orbit.true_anomaly_at(orbit.period(), 0.0), WithinAbs(2 * constants::pi, 1e-10));
  CHECK_THAT(orbit.true_anomaly_at(0.5 * orbit.period(), 0.0), WithinAbs(constants::pi, 1e-10));
  for (double nu : {0.2, 2.5, -1.0})
    CHECK_THAT(true_from_eccentric(eccentric_from_true(nu, 0.3625), 0.3625), WithinAbs(nu, 1e-14));
}

TEST_CASE("osculating elements recover the orbit", "[kepler]") {
  const double mu = constants::mu_earth;
  const auto orbit = KeplerOrbit::from_perigee(mu, 6.728e6, 0.25, constants::pi / 2);
  const auto s = orbit.state(1.2);
  const auto el = osculating_elements(s.position, s.velocity, mu);
  CHECK_THAT(el.eccentricity, WithinRel(0.25, 1e-12));
  CHECK_THAT(el.semi_major_axis, WithinRel(orbit.p / (1 - 0.0625), 1e-12));
  CHECK_THAT(el.arg_perigee, WithinAbs(constants::pi / 2, 1e-12));
  CHECK_THAT(el.true_anomaly, WithinAbs(1.2, 1e-12));
  CHECK_THAT(el.inclination, WithinAbs(0.0, 1e-15));
}
