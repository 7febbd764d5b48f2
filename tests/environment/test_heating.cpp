// Heating kernels: view-factor limits, the heat flows against hand-written closed forms, the
// relaxation of dT/dt to the radiative equilibrium in sun and in shadow, and thermal expansion.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>

#include "tether/constants.hpp"
#include "tether/environment/heating.hpp"
#include "tether/environment/solar.hpp"
#include "tether/integrator.hpp"
#include "tether/kepler.hpp"

using namespace tether;
using namespace tether::environment;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double re = constants::earth_radius;
constexpr double sigma = constants::stefan_boltzmann;
constexpr double pi = constants::pi;
const Vec3 e_sun = Vec3::UnitX();
const double r_orbit = re + 350e3;

// One segment with fixed geometry; the state is its temperature. This is the per-segment
// composition the full model uses: the solar term is gated by the shadow test at the centre.
struct SegmentHeat {
  ThermalParameters p;
  Vec3 segment;  // [m]
  Vec3 centre;   // [m]
  double mass;   // [kg]
  Eigen::Index dimension() const { return 1; }
  void operator()(const State& x, State& dxdt, double /*t*/) const {
    const double length = segment.norm();
    const double phi_s = in_shadow(centre, e_sun, re) ? 0.0 : solar_heating_power(p, constants::solar_flux, segment, e_sun);
    const double phi_e = earth_ir_power(p, constants::earth_temperature, length, view_factor(centre, re));
    dxdt[0] = temperature_rate(p, phi_s, phi_e, emitted_power(p, x[0], length), mass);
  }
};
static_assert(System<SegmentHeat>);

// Linearised relaxation time c_t m / (4 ε σ T³ π d ℓ) [s].
double relaxation_time(const ThermalParameters& p, double mass, double length, double temperature) {
  return p.heat_capacity * mass / (4.0 * p.epsilon_t * sigma * std::pow(temperature, 3) * pi * p.diameter * length);
}

double relax(const SegmentHeat& seg, double t_end) {
  IntegratorSettings settings;
  settings.rtol = 1e-10;
  settings.atol = 1e-10;
  State x0(1);
  x0[0] = seg.p.T_st;  // every T_j starts at T_st (physics.md §4)
  const State x = integrate_observed(seg, x0, 0.0, t_end, t_end, settings, [](double, const State&) { return true; });
  return x[0];
}

}  // namespace

TEST_CASE("view factor: half at the surface, (R_E/r)^2/4 far away", "[heating]") {
  CHECK_THAT(view_factor(Vec3(re, 0, 0), re), WithinRel(0.5, 1e-15));
  // Series ½(1 - sqrt(1 - x²)) = x²/4 (1 + x²/4 + ...): at x = 0.01 the next term is 2.5e-5.
  const double far = 100.0 * re;
  CHECK_THAT(view_factor(Vec3(0, 0, far), re), WithinRel(0.25 * (re / far) * (re / far), 5e-5));
  // It is the fraction of the sky the Earth disc fills, ½(1 - cos θ_h), sin θ_h = R_E/r.
  CHECK_THAT(view_factor(Vec3(0, r_orbit, 0), re), WithinRel(0.5 * (1.0 - std::cos(std::asin(re / r_orbit))), 1e-12));
}

TEST_CASE("heat flows match physics.md section 4", "[heating]") {
  const ThermalParameters p;
  const double length = 500.0, d = 1.1283791670955126e-3;
  CHECK_THAT(p.diameter, WithinRel(std::sqrt(4.0 * 1e-6 / pi), 1e-15));
  const Vec3 perp(0.0, 0.0, length);
  CHECK_THAT(solar_heating_power(p, 1372.0, perp, e_sun), WithinRel(0.9 * 1372.0 * d * length, 1e-14));
  // The solar input shares the |sin β| projection of the pressure kernel: half at β = 30°.
  const Vec3 seg30 = length * Vec3(std::cos(pi / 6), std::sin(pi / 6), 0.0);
  CHECK_THAT(solar_heating_power(p, 1372.0, seg30, e_sun), WithinRel(0.5 * 0.9 * 1372.0 * d * length, 1e-14));
  CHECK(solar_heating_power(p, 1372.0, length * e_sun, e_sun) == 0.0);
  const double f = 0.3;
  CHECK_THAT(earth_ir_power(p, 288.0, length, f), WithinRel(0.9 * 5.67e-8 * std::pow(288.0, 4) * pi * d * length * f, 1e-14));
  CHECK_THAT(emitted_power(p, 300.0, length), WithinRel(0.9 * 5.67e-8 * std::pow(300.0, 4) * pi * d * length, 1e-14));
  CHECK_THAT(temperature_rate(p, 3.0, 2.0, 1.0, 2.5), WithinRel(4.0 / (1420.0 * 2.5), 1e-15));
}

TEST_CASE("a lit segment relaxes to the radiative equilibrium temperature", "[heating]") {
  const ThermalParameters p;
  const double length = 500.0, mass = 5e-3 * length;  // one element of the default tether
  const SegmentHeat seg{p, Vec3(0.0, 0.0, length), Vec3(0.0, r_orbit, 0.0), mass};  // β = 90°, lit
  REQUIRE_FALSE(in_shadow(seg.centre, e_sun, re));

  // Oracle: ε σ T⁴ π d ℓ = α_sr I_s d ℓ + α_er σ T_e⁴ π d ℓ f, so d ℓ cancels.
  const double f = 0.5 * (1.0 - std::sqrt(1.0 - std::pow(re / r_orbit, 2)));
  const double t_eq = std::pow((0.9 * 1372.0 / pi + 0.9 * 5.67e-8 * std::pow(288.0, 4) * f) / (0.9 * 5.67e-8), 0.25);
  const double absorbed = solar_heating_power(p, constants::solar_flux, seg.segment, e_sun) +
                          earth_ir_power(p, constants::earth_temperature, length, view_factor(seg.centre, re));
  const double t_kernel = radiative_equilibrium_temperature(p, absorbed, length);
  CHECK_THAT(t_kernel, WithinRel(t_eq, 1e-13));
  CHECK_THAT(emitted_power(p, t_kernel, length), WithinRel(absorbed, 1e-13));

  // 30 of the slowest relaxation times leave e^-30 ≈ 1e-13 of the 24 K initial offset; the
  // integrator's error (rtol 1e-10 of ~300 K ≈ 3e-8 K, damped by the stable relaxation) dominates.
  // Hence 1e-6 K.
  const double tau = std::max(relaxation_time(p, mass, length, p.T_st), relaxation_time(p, mass, length, t_eq));
  const double t_final = relax(seg, 30.0 * tau);
  INFO(std::setprecision(12) << "tau = " << tau << " s, T(30 tau) = " << t_final << " K, closed form T_eq = " << t_eq
                             << " K");
  CHECK_THAT(t_final, WithinAbs(t_eq, 1e-6));

  // Thermal expansion of the element's natural length: Δℓ_e = ℓ_e,0 α_l ΔT. Forming ℓ - ℓ0
  // cancels ~3 digits (ε ℓ0 / Δℓ ≈ 1e-12), so 1e-9 relative is a safe bound.
  const double l0 = length;
  CHECK(natural_length(l0, p.alpha_l, p.T_st, p.T_st) == l0);
  const double grown = natural_length(l0, p.alpha_l, t_final, p.T_st);
  INFO("natural length grows by " << grown - l0 << " m for dT = " << t_final - p.T_st << " K");
  CHECK_THAT(grown - l0, WithinRel(l0 * 1.5e-5 * (t_final - 293.0), 1e-9));
}

TEST_CASE("a shadowed segment relaxes toward the Earth-IR balance", "[heating]") {
  const ThermalParameters p;
  const double length = 500.0, mass = 5e-3 * length;
  const SegmentHeat seg{p, Vec3(0.0, 0.0, length), Vec3(-r_orbit, 0.0, 0.0), mass};  // anti-sun point
  REQUIRE(in_shadow(seg.centre, e_sun, re));

  // Oracle: ε σ T⁴ = α_er σ T_e⁴ f, i.e. T = T_e (α_er f / ε)^¼.
  const double f = 0.5 * (1.0 - std::sqrt(1.0 - std::pow(re / r_orbit, 2)));
  const double t_eq = 288.0 * std::pow(0.9 * f / 0.9, 0.25);
  const double absorbed = earth_ir_power(p, constants::earth_temperature, length, view_factor(seg.centre, re));
  CHECK_THAT(radiative_equilibrium_temperature(p, absorbed, length), WithinRel(t_eq, 1e-13));

  // Same argument as the lit case: 30 slowest relaxation times (the 73 K offset decays to ~1e-11 K).
  const double tau = std::max(relaxation_time(p, mass, length, p.T_st), relaxation_time(p, mass, length, t_eq));
  const double t_final = relax(seg, 30.0 * tau);
  INFO(std::setprecision(12) << "tau = " << tau << " s, T(30 tau) = " << t_final << " K, closed form T_eq = " << t_eq
                             << " K");
  CHECK_THAT(t_final, WithinAbs(t_eq, 1e-6));
  const double l0 = length;
  CHECK_THAT(natural_length(l0, p.alpha_l, t_final, p.T_st) - l0, WithinRel(l0 * 1.5e-5 * (t_final - 293.0), 1e-9));
}
