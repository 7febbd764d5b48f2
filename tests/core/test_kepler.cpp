// Kepler utilities against closed forms: vis-viva, angular momentum, Kepler's equation.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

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

TEST_CASE("quarter_turn_time: nu advances by a quarter turn on a circle, by less on an ellipse",
          "[kepler]") {
  // Oracle: Kepler's equation (true_anomaly_at), from starts all round the orbit.
  for (const double e : {0.0, 0.3, 0.7}) {
    const auto orbit = KeplerOrbit::from_perigee(constants::mu_earth, 6.728e6, e, 0.0);
    const double tau = orbit.quarter_turn_time();
    for (int k = 0; k < 16; ++k) {
      const double nu0 = 2.0 * constants::pi * k / 16.0;
      // the advance, reduced to (−π, π]: under a turn, so no turn is lost
      const double advance = std::remainder(orbit.true_anomaly_at(tau, nu0) - nu0, 2.0 * constants::pi);
      INFO("e = " << e << ", nu0 = " << nu0);
      CHECK(advance > 0.0);
      // ν̇ peaks at perigee only, so on an ellipse every quarter-turn time falls short of π/2
      if (e == 0.0) CHECK_THAT(advance, WithinRel(0.5 * constants::pi, 1e-12));
      else CHECK(advance < 0.5 * constants::pi);
    }
  }
}

TEST_CASE("AnomalyRates folds the constants without changing r, nu_dot, nu_ddot or mu/r^2", "[kepler]") {
  const double mu = constants::mu_earth;
  // AnomalyRates takes sin ν and cos ν from sin_cos.hpp, the direct forms from glibc: they
  // differ by up to eps (test below). Through w = 1 + e cos ν that is a relative e·eps/w in r,
  // 2e·eps/w in ν̇ and μ/r², and in ν̈ = −2(μ/p³) e sin ν w³, relative to ν̇² = (μ/p³) w⁴,
  // 2e·eps/w from sin ν plus (2e|sin ν|/w)(3e·eps/w) from w³: up to 40 eps near the apogee of
  // e = 0.9. The rest is rounding: the folded constants are rounded once, the direct forms per call.
  const double eps = 2.3e-16;
  for (double e : {0.0, 0.1, 0.3625, 0.9}) {
    const auto orbit = KeplerOrbit::from_perigee(mu, constants::earth_radius + 350e3, e, 0.0);
    const AnomalyRates rates(orbit);
    for (double nu : {0.0, 0.7, 2.0, 3.1, 5.5, 940.0}) {
      const AnomalyRates::Values v = rates(nu);
      const double w = 1.0 + e * std::cos(nu), trig = e * eps / w;
      CHECK_THAT(v.radius, WithinRel(orbit.radius(nu), 4e-16 + trig));
      CHECK_THAT(v.nu_dot, WithinRel(orbit.nu_dot(nu), 1e-15 + 2.0 * trig));
      CHECK_THAT(v.nu_ddot, WithinAbs(orbit.nu_ddot(nu), (1e-15 + 2.0 * trig + 2.0 * e * std::abs(std::sin(nu)) / w * 3.0 * trig) *
                                                            std::abs(orbit.nu_dot(nu) * orbit.nu_dot(nu))));
      CHECK_THAT(v.mu_over_r2, WithinRel(mu / (orbit.radius(nu) * orbit.radius(nu)), 1e-15 + 2.0 * trig));
    }
  }
}

TEST_CASE("sin_cos is within one ulp of 1 of glibc's sin and cos", "[kepler]") {
  // glibc's are correctly rounded here (within 5.6e-17 of long-double references) and
  // sin_cos.hpp's within 1.7e-16 (measured on 2e6 arguments), so they differ by at most 2.3e-16.
  std::mt19937_64 random(14);
  std::uniform_real_distribution<double> orbits(-2e4, 2e4), wide(-1e9, 1e9), small(-1e-3, 1e-3);
  double worst = 0.0;
  const auto check = [&](double x) {
    const SinCos t = sin_cos(x);
    worst = std::max({worst, std::abs(t.sin - std::sin(x)), std::abs(t.cos - std::cos(x))});
  };
  for (int i = 0; i < 100000; ++i) {
    check(orbits(random));  // ν over the 150 to 3000 orbits of a sweep point
    check(wide(random));
    check(small(random));
    check(std::round(orbits(random)) * (constants::pi / 2) + 1e-12 * small(random));  // near a zero of sin or cos
  }
  CHECK(worst <= 2.3e-16);
  // Exact where the models need it: a circular orbit's constants come from ν = 0.
  CHECK(sin_cos(0.0).sin == 0.0);
  CHECK(sin_cos(0.0).cos == 1.0);
  // Outside |x| < 2^30, and for NaN and infinities, std::sin and std::cos.
  for (double x : {1073741824.0, -3e12, std::numeric_limits<double>::infinity()}) {
    const SinCos t = sin_cos(x);
    CHECK((t.sin == std::sin(x) || (std::isnan(t.sin) && std::isnan(std::sin(x)))));
    CHECK((t.cos == std::cos(x) || (std::isnan(t.cos) && std::isnan(std::cos(x)))));
  }
  CHECK(std::isnan(sin_cos(std::numeric_limits<double>::quiet_NaN()).sin));
}

TEST_CASE("sin_cos of four lanes gives each lane the bits of sin_cos of one double", "[kepler][lanes]") {
  // Both run one template (the reduction, the polynomials, the quadrant), so the lanes must
  // agree bit for bit; k mod 4 comes from floor in the lanes and from an integer in the
  // scalar code, which the quadrant boundaries and negative k check.
  std::mt19937_64 random(15);
  std::uniform_real_distribution<double> orbits(-2e4, 2e4), small(-1e-3, 1e-3);
  long differing = 0;
  const auto check = [&](Lanes x) {
    const BasicSinCos<Lanes> t = sin_cos(x);
    for (int i = 0; i < lane_count; ++i) {
      const SinCos one = sin_cos(x[i]);
      const bool same_sin = t.sin[i] == one.sin || (std::isnan(t.sin[i]) && std::isnan(one.sin));
      const bool same_cos = t.cos[i] == one.cos || (std::isnan(t.cos[i]) && std::isnan(one.cos));
      if (!same_sin || !same_cos) ++differing;
    }
  };
  for (int i = 0; i < 20000; ++i) {
    check(Lanes{orbits(random), orbits(random), small(random), -orbits(random)});
    const double k = std::round(orbits(random));
    check(Lanes{k * (constants::pi / 2), (k + 1) * (constants::pi / 2) + 1e-12 * small(random),
                -k * (constants::pi / 2) - 1e-9 * small(random), (k + 2) * (constants::pi / 4)});
  }
  // One lane out of the reduced range sends all four through the scalar path.
  check(Lanes{0.5, 3e12, std::numeric_limits<double>::infinity(), -1.0});
  check(Lanes{0.0, -0.0, std::numeric_limits<double>::quiet_NaN(), 1073741823.0});
  CHECK(differing == 0);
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
