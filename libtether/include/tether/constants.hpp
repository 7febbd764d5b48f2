#pragma once
// Physical constants, SI units. Source: Yu, Jin & Wen (2016) and physics.md §1.
namespace tether::constants {

inline constexpr double pi = 3.14159265358979323846;
inline constexpr double mu_earth = 3.986e14;          // Earth gravitational parameter μ_E [m^3/s^2]
inline constexpr double earth_radius = 6378e3;        // equatorial radius R_E [m]
inline constexpr double j2 = 1.0826e-3;               // second zonal harmonic J2 [-]
inline constexpr double earth_rotation = 7.292115e-5; // Earth spin rate ω_E [rad/s]
inline constexpr double solar_flux = 1372.0;          // solar constant I_s [W/m^2]
inline constexpr double stefan_boltzmann = 5.67e-8;   // σ [W/(m^2 K^4)]
inline constexpr double earth_temperature = 288.0;    // Earth equivalent blackbody T_e [K]
inline constexpr double solar_pressure = 4.65e-6;     // P_sun [N/m^2]
inline constexpr double min_altitude = 100e3;         // below this the atmosphere model is invalid [m]
inline constexpr double max_drag_altitude = 600e3;    // top of the density fit's range, 200-600 km (physics.md §4) [m]

}  // namespace tether::constants
