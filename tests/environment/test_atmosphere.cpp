// Atmosphere and drag kernels: the density law against its closed form and the values quoted in
// physics.md §4, the co-rotating wind, and the orbit-averaged decay of a circular orbit.
#include <catch2/catch.hpp>

#include <cmath>

#include "tether/constants.hpp"
#include "tether/environment/atmosphere.hpp"
#include "tether/environment/gravity.hpp"
#include "tether/integrator.hpp"
#include "tether/kepler.hpp"

using namespace tether;
using namespace tether::environment;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double mu = constants::mu_earth;
constexpr double re = constants::earth_radius;
const double delta = 15.0 * constants::pi / 180.0;
const Vec3 spin_axis(0.0, std::sin(delta), std::cos(delta));

// Point mass + drag satellite, x = (r, v).
struct DragSatellite {
  AtmosphereModel atmosphere;
  double omega_e;        // [rad/s]
  double cd;             // [-]
  double area;           // [m²]
  double mass;           // [kg]
  Eigen::Index dimension() const { return 6; }
  void operator()(const State& x, State& dxdt, double /*t*/) const {
    const Vec3 r = x.head<3>();
    const Vec3 v = x.segment<3>(3);
    const double rho = atmosphere.density(r.norm() - re);
    const Vec3 force = drag_force(co_rotating_wind_velocity(r, v, omega_e, spin_axis), rho, cd, area);
    dxdt.head<3>() = v;
    dxdt.segment<3>(3) = point_mass_acceleration(r, mu) + force / mass;
  }
};
static_assert(System<DragSatellite>);

double semi_major_axis(const State& x) {  // vis-viva
  return 1.0 / (2.0 / x.head<3>().norm() - x.segment<3>(3).squaredNorm() / mu);
}

}  // namespace

TEST_CASE("density follows the linear scale-height law", "[atmosphere]") {
  const AtmosphereModel atm;
  // Oracle: the formula of physics.md §4 with the constants written out independently.
  auto closed_form = [](double h) { return 3.6e-10 * std::pow(1.0 + 0.1 * (h - 200e3) / 37.4e3, -11.0); };
  for (double h : {200e3, 350e3, 600e3}) CHECK_THAT(atm.density(h), WithinRel(closed_form(h), 1e-14));
  CHECK(atm.density(200e3) == atm.rho_r);

  // physics.md quotes two significant digits: agreement to half a unit in the last digit.
  INFO("rho(350 km) = " << atm.density(350e3) << ", rho(600 km) = " << atm.density(600e3));
  CHECK_THAT(atm.density(350e3), WithinAbs(8.8e-12, 0.05e-12));
  CHECK_THAT(atm.density(600e3), WithinAbs(1.2e-13, 0.05e-13));

  double previous = atm.density(200e3);
  bool monotone = true;
  for (double h = 201e3; h <= 600e3; h += 1e3) {
    const double rho = atm.density(h);
    monotone = monotone && rho < previous;
    previous = rho;
  }
  CHECK(monotone);
}

TEST_CASE("co-rotating wind vanishes for a point fixed to the rotating Earth", "[atmosphere]") {
  const double w = constants::earth_rotation;
  const Vec3 r(3.0e6, -4.0e6, 4.5e6);
  // A point at rest in the Earth-fixed frame moves with v = ω k × r, so it sees no wind.
  const Vec3 v_fixed = w * spin_axis.cross(r);
  CHECK(co_rotating_wind_velocity(r, v_fixed, w, spin_axis).norm() < 1e-15 * v_fixed.norm());
  // On the spin axis the atmosphere does not move; with ω_E = 0 the relative velocity is v.
  const Vec3 v(7.0e3, -1.0e3, 2.0e2);
  CHECK((co_rotating_wind_velocity(6.7e6 * spin_axis, v, w, spin_axis) - v).norm() < 1e-12);
  CHECK(co_rotating_wind_velocity(r, v, 0.0, spin_axis) == v);
}

TEST_CASE("drag force is quadratic and opposes the relative velocity", "[atmosphere]") {
  const Vec3 v_rel(7.5e3, 1.0e2, -3.0e1);
  const double rho = 8.8e-12, cd = 2.2, area = 100.0;
  const Vec3 f = drag_force(v_rel, rho, cd, area);
  CHECK_THAT(f.norm(), WithinRel(0.5 * cd * rho * area * v_rel.squaredNorm(), 1e-14));
  CHECK_THAT(f.normalized().dot(v_rel.normalized()), WithinRel(-1.0, 1e-15));
  CHECK((drag_force(2.0 * v_rel, rho, cd, area) - 4.0 * f).norm() < 1e-14 * f.norm());
}

TEST_CASE("drag decays a circular orbit at -rho C_D (S/m) sqrt(mu a)", "[atmosphere]") {
  // Oracle: for a circular orbit dE/dt = F·v/m = -½ρ C_D (S/m) v³ with E = -μ/(2a) and v² = μ/a
  // gives da/dt = -ρ C_D (S/m) sqrt(μ a).
  // S/m = 0.1 m²/kg makes da/dt ≈ -0.1 m/s: a decays ≈ 1.6 km in 3 orbits, resolved to ~1e-7 by
  // the integrator (a is known to ~1e-4 m at rtol 1e-11), while ρ changes only ~3% along the way,
  // so ρ at the mean altitude is accurate to second order (~1e-4).
  const AtmosphereModel atmosphere;
  const DragSatellite sat{atmosphere, 0.0, 2.2, 10.0, 100.0};
  const double rp = re + 350e3;
  const double period = 2.0 * constants::pi * std::sqrt(rp * rp * rp / mu);
  State x0(6);
  x0 << 0.0, rp, 0.0, -std::sqrt(mu / rp), 0.0, 0.0;

  IntegratorSettings settings;
  settings.rtol = 1e-11;
  settings.atol = 1e-8;
  const double duration = 3.0 * period;
  const State x1 = integrate_observed(sat, x0, 0.0, duration, duration, settings,
                                      [](double, const State&) { return true; });
  const double a0 = semi_major_axis(x0), a1 = semi_major_axis(x1);
  const double a_mean = 0.5 * (a0 + a1);
  const double rate = (a1 - a0) / duration;
  const double expected = -atmosphere.density(a_mean - re) * sat.cd * (sat.area / sat.mass) * std::sqrt(mu * a_mean);
  INFO("a decayed by " << a0 - a1 << " m; measured da/dt " << rate << " m/s, theory " << expected
                                << " m/s, relative difference " << rate / expected - 1.0);
  // 2%: the oracle is exact for a circular orbit; the residual eccentricity induced by drag and
  // the curvature of ρ(h) over 1.6 km contribute ~1e-4.
  CHECK_THAT(rate, WithinRel(expected, 0.02));
}
