#pragma once
// Tether heating and thermal expansion, per segment j (physics.md §4, "Heating", and §5).
//
//   c_t m_j dT_j/dt = φ_s + φ_e - φ_t
//   φ_s = α_sr I_s d ℓ |sin β|              (lit only; 0 in shadow)
//   φ_e = α_er σ T_e⁴ π d ℓ f,   f = ½ [1 - sqrt(1 - (R_E/|r_c|)²)]
//   φ_t = ε_t σ T⁴ π d ℓ
//   T_eq = [(φ_s + φ_e) / (ε_t σ π d ℓ)]^¼  (input = emission)
//   ℓ_e(T) = ℓ_e,0 [1 + α_l (T - T_st)]
//
// symbol  unit        meaning
//   T     K           segment temperature (state variable; starts at T_st)
//   m_j   kg          segment mass;  ℓ  m  current segment length;  r_c  m  segment centre
//   d     m           tether diameter
//   β     rad         angle between the segment and e_sun (solar.hpp: abs_sin_beta)
//   I_s   W/m²        solar flux (constants::solar_flux)
//   T_e   K           Earth equivalent blackbody temperature (constants::earth_temperature)
//   σ     W/(m² K⁴)   Stefan-Boltzmann constant (constants::stefan_boltzmann)
//   f     -           view factor of the Earth disc seen from r_c
//   α_sr, α_er, ε_t   solar absorptivity, Earth-IR absorptivity, IR emissivity [-]
//   c_t   J/(kg K)    specific heat;  α_l  1/K  linear expansion coefficient
//   φ     W           heat flows
//
// Why these forms: the solar input uses the segment's projected width d ℓ |sin β| (the same
// projection as solar pressure); Earth IR and emission see the whole lateral surface π d ℓ.
// Conduction between segments (~1e-5 W) is neglected, as in the paper. The solar kernel is
// unmasked: the model multiplies by its shadow test at r_c (solar.hpp: in_cylindrical_shadow),
// the same mask it applies to solar pressure.
// Source: physics.md §4, §5 (defaults); Yu, Jin & Wen (2016), §2.
#include <Eigen/Core>

#include <cmath>

#include "tether/constants.hpp"
#include "tether/environment/solar.hpp"
#include "tether/kepler.hpp"

namespace tether::environment {

// Thermo-optical and thermal properties of the tether; defaults are physics.md §5.
struct ThermalParameters {
  double alpha_sr = 0.9;                     // solar absorptivity α_sr [-]
  double alpha_er = 0.9;                     // Earth-IR absorptivity α_er [-]
  double epsilon_t = 0.9;                    // IR emissivity ε_t [-]
  double heat_capacity = 1420.0;             // specific heat c_t [J/(kg K)] (aramid)
  double alpha_l = 1.5e-5;                   // linear thermal expansion α_l [1/K]
  double T_st = 293.0;                       // reference (and initial) temperature T_st [K]
  double diameter = 1.1283791670955126e-3;  // d = sqrt(4A/π) for A = 1e-6 m² [m]
};

// The heat flows' constant factors: φ_s = solar · ℓ|sin β|, φ_e = earth_ir · ℓ f and
// φ_t = emission · T⁴ ℓ. The model folds them once into HeatingCoefficients, since it
// evaluates the flows per segment per RHS call.
inline double solar_coefficient(const ThermalParameters& p, double solar_flux) noexcept {
  return p.alpha_sr * solar_flux * p.diameter;  // α_sr I_s d [W/m]
}
inline double earth_ir_coefficient(const ThermalParameters& p, double earth_temperature) noexcept {
  const double te2 = earth_temperature * earth_temperature;
  return p.alpha_er * constants::stefan_boltzmann * te2 * te2 * constants::pi * p.diameter;  // [W/m]
}
inline double emission_coefficient(const ThermalParameters& p) noexcept {
  return p.epsilon_t * constants::stefan_boltzmann * constants::pi * p.diameter;  // [W/(m K⁴)]
}

struct HeatingCoefficients {
  double solar, earth_ir, emission;
  HeatingCoefficients(const ThermalParameters& p, double solar_flux, double earth_temperature) noexcept
      : solar(solar_coefficient(p, solar_flux)),
        earth_ir(earth_ir_coefficient(p, earth_temperature)),
        emission(emission_coefficient(p)) {}
};

// f = ½[1 - sqrt(1 - (R_E/|r_c|)²)] [-]; ½ at the surface, → (R_E/r)²/4 far away.
// The first form takes |r_c|² [m²], so that no square root of it is needed.
inline double view_factor_of_squared_distance(double r_c2, double re) noexcept {
  return 0.5 * (1.0 - std::sqrt(1.0 - re * re / r_c2));
}
// df/d|r_c|² = −R_E² / (4 |r_c|⁴ sqrt(1 − (R_E/|r_c|)²)) [1/m²], so ∂f/∂r_c = 2 (df/d|r_c|²) r_c.
inline double view_factor_slope(double r_c2, double re) noexcept {
  const double q = re * re / r_c2;
  return -0.25 * q / (r_c2 * std::sqrt(1.0 - q));
}
inline double view_factor(const Vec3& r_c, double re) noexcept {
  return view_factor_of_squared_distance(r_c.squaredNorm(), re);
}

// φ_s = α_sr I_s d ℓ |sin β| [W], unmasked (the caller zeroes it in shadow).
inline double solar_heating_power(const ThermalParameters& p, double solar_flux, const Vec3& segment,
                                  const Vec3& e_sun) noexcept {
  return solar_coefficient(p, solar_flux) * sunlit_projected_length(segment, e_sun);
}

// φ_e = α_er σ T_e⁴ π d ℓ f [W], from the folded coefficient or from the parameters.
inline double earth_ir_power(double earth_ir, double length, double view) noexcept { return earth_ir * length * view; }
inline double earth_ir_power(const ThermalParameters& p, double earth_temperature, double length,
                             double view) noexcept {
  return earth_ir_power(earth_ir_coefficient(p, earth_temperature), length, view);
}

// φ_t = ε_t σ T⁴ π d ℓ [W], from the folded coefficient or from the parameters.
inline double emitted_power(double emission, double temperature, double length) noexcept {
  const double t2 = temperature * temperature;
  return emission * t2 * t2 * length;
}
inline double emitted_power(const ThermalParameters& p, double temperature, double length) noexcept {
  return emitted_power(emission_coefficient(p), temperature, length);
}

// dT/dt = (φ_s + φ_e - φ_t) / (c_t m_j) [K/s].
inline double temperature_rate(const ThermalParameters& p, double phi_s, double phi_e, double phi_t,
                               double mass) noexcept {
  return (phi_s + phi_e - phi_t) / (p.heat_capacity * mass);
}

// Temperature at which emission balances the absorbed power φ_s + φ_e of a segment of length ℓ [K].
inline double radiative_equilibrium_temperature(const ThermalParameters& p, double absorbed_power,
                                                double length) noexcept {
  return std::sqrt(std::sqrt(absorbed_power /
                             (p.epsilon_t * constants::stefan_boltzmann * constants::pi * p.diameter * length)));
}

// ℓ_e(T) = ℓ_e,0 [1 + α_l (T - T_st)] [m].
inline double natural_length(double l0, double alpha_l, double temperature, double T_st) noexcept {
  return l0 * (1.0 + alpha_l * (temperature - T_st));
}

}  // namespace tether::environment
