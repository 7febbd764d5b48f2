#pragma once
// Earth gravity: point mass plus the J2 zonal perturbation (physics.md §4, "Gravity with J2").
//
//   V    = -(μ/r) [1 - J2 (R_E/r)² P2(sin φ)],   P2(x) = (3x² - 1)/2,   sin φ = (r·k)/r
//   g    = -∇V = -μ r/r³ - (3/2) J2 μ R_E²/r⁵ [(1 - 5 (r·k)²/r²) r + 2 (r·k) k]
//
// symbol  unit      meaning
//   r     m         position of the point, inertial frame O-XYZ (geocentric)
//   μ     m³/s²     gravitational parameter (constants::mu_earth)
//   R_E   m         reference (equatorial) radius of the harmonic (constants::earth_radius)
//   J2    -         second zonal harmonic (constants::j2)
//   k     -         unit vector of Earth's spin axis; (0, sin δ, cos δ) in O-XYZ (physics.md §2)
//   g     m/s²      acceleration;  V  m²/s² (J/kg): potential per unit mass
//
// The point-mass and J2 parts are separate kernels (and gravity_coefficients, the model's
// form, takes a switch) so a model can switch J2 off at no cost, and the potentials are here
// so that a model can ship its energy invariant (E = v²/2 + V_pm + V_J2 per unit mass,
// conserved while gravity is the only force).
// k is an argument, not fixed to Z, because the orbit plane, not the equator, is XY.
// Source: standard zonal-harmonic expansion (e.g. Vallado, Fundamentals of Astrodynamics and Applications);
// paper: Yu, Jin & Wen (2016), §2.
#include <Eigen/Core>

#include <cmath>

#include "tether/kepler.hpp"

namespace tether::environment {

// -μ r / r³  [m/s²]
inline Vec3 point_mass_acceleration(const Vec3& r, double mu) noexcept {
  const double r2 = r.squaredNorm();
  const double inv_r3 = 1.0 / (r2 * std::sqrt(r2));
  return (-mu * inv_r3) * r;
}

// -μ / r  [m²/s²]
inline double point_mass_potential(const Vec3& r, double mu) noexcept { return -mu / r.norm(); }

// V(r + ρ) − V(r) of the point mass, −μ (1/|r+ρ| − 1/|r|), without cancellation [m²/s²]:
// μ (2 r·ρ + |ρ|²) / (|r| |r+ρ| (|r| + |r+ρ|)). For a tether node ρ below M, whose potentials
// differ in their seventh digit.
inline double point_mass_potential_difference(const Vec3& r, const Vec3& rho, double mu) noexcept {
  const double a = r.norm(), b = (r + rho).norm();
  return mu * (2.0 * r.dot(rho) + rho.squaredNorm()) / (a * b * (a + b));
}

// J2 perturbing acceleration only (add point_mass_acceleration for the total)  [m/s²].
inline Vec3 j2_acceleration(const Vec3& r, double mu, double re, double j2, const Vec3& k) noexcept {
  const double r2 = r.squaredNorm();
  const double r_norm = std::sqrt(r2);
  const double z = r.dot(k);  // distance above the equatorial plane [m]
  const double factor = -1.5 * j2 * mu * re * re / (r2 * r2 * r_norm);
  return factor * ((1.0 - 5.0 * z * z / r2) * r + (2.0 * z) * k);
}

// The same field in coefficient form, g = radial r + axial k, from the caller's 1/|r| [1/m]
// and z = r·k [m]:
//   radial = −μ/r³ + f (1 − 5 z²/r²)  [1/s²],   axial = 2 f z  [m/s²],   f = −(3/2) J2 μ R_E²/r⁵
// (f = 0 unless with_j2). The lumped-mass model evaluates it for all nodes in one vectorised
// pass, after another has taken every node's 1/|r|: the square root and division are most
// of this kernel's cost.
struct GravityCoefficients {
  double radial;  // [1/s²]
  double axial;   // [m/s²]
};
inline GravityCoefficients gravity_coefficients(double inv_r, double z, double mu, double re, double j2,
                                                bool with_j2) noexcept {
  const double inv_r2 = inv_r * inv_r;
  const double mu_inv_r3 = mu * inv_r2 * inv_r;
  if (!with_j2) return {-mu_inv_r3, 0.0};
  const double f = -1.5 * j2 * re * re * mu_inv_r3 * inv_r2;
  return {-mu_inv_r3 + f * (1.0 - 5.0 * z * z * inv_r2), 2.0 * f * z};
}

// ∂g/∂r of the same field [1/s²], from the caller's r, 1/|r| and z = r·k:
//   ∂g/∂r = radial I + a r rᵀ + b (r kᵀ + k rᵀ) + c k kᵀ,
//   a = 3μ/r⁵ + f (35 z²/r⁴ − 5/r²)  [1/(s² m²)],  b = −10 f z/r²  [1/(s² m)],  c = 2 f  [1/s²]
// (differentiate radial and axial above; symmetric, as the gradient of a potential's gradient).
inline Eigen::Matrix3d gravity_gradient(const Vec3& r, double inv_r, double z, const Vec3& k, double mu, double re,
                                        double j2, bool with_j2) noexcept {
  const GravityCoefficients g = gravity_coefficients(inv_r, z, mu, re, j2, with_j2);
  const double inv_r2 = inv_r * inv_r;
  const double mu_inv_r5 = mu * inv_r2 * inv_r2 * inv_r;
  const double f = with_j2 ? -1.5 * j2 * re * re * mu_inv_r5 : 0.0;
  const double a = 3.0 * mu_inv_r5 + f * (35.0 * z * z * inv_r2 - 5.0) * inv_r2;
  const double b = -10.0 * f * z * inv_r2;
  Eigen::Matrix3d m = a * r * r.transpose() + b * (r * k.transpose() + k * r.transpose()) + 2.0 * f * k * k.transpose();
  m.diagonal().array() += g.radial;
  return m;
}

// J2 part of the potential per unit mass: +(μ/r) J2 (R_E/r)² P2(sin φ)  [m²/s²].
inline double j2_potential(const Vec3& r, double mu, double re, double j2, const Vec3& k) noexcept {
  const double r2 = r.squaredNorm();
  const double r_norm = std::sqrt(r2);
  const double sin2_phi = r.dot(k) * r.dot(k) / r2;
  return mu * j2 * re * re / (r2 * r_norm) * 0.5 * (3.0 * sin2_phi - 1.0);
}

}  // namespace tether::environment
