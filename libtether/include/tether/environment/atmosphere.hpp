#pragma once
// Upper atmosphere and aerodynamic drag (physics.md §4, "Atmosphere and drag").
//
//   ρ_a(h) = ρ_r [1 + μ_r (h - h_r)/H_r]^-(1 + 1/μ_r),     h = |r| - R_E
//   v_r    = v - ω_E k × r                                 (atmosphere co-rotates with Earth)
//   F_D    = -½ C_D ρ_a S |v_r| v_r
//
// symbol  unit      meaning
//   ρ_r   kg/m³     density at the reference altitude h_r
//   μ_r   -         gradient of the scale height, dH/dh (0.1)
//   h_r   m         reference altitude (200 km)
//   H_r   m         scale height at h_r (37.4 km)
//   ω_E   rad/s     Earth spin rate (constants::earth_rotation; 0 switches co-rotation off)
//   k     -         unit spin axis;  r, v in m, m/s (inertial)
//   C_D   -         drag coefficient;  S  m²  frontal area (d·l_e for a bead)
//   F_D   N         drag force
//
// The "linear scale-height" law is the hydrostatic density of an atmosphere whose scale height
// grows linearly, H(h) = H_r + μ_r (h - h_r): hydrostatics, d(ρH)/dh = -ρ, gives ρ ∝ H^-(1+1/μ_r).
// It gives 8.8e-12 kg/m³ at 350 km and 1.2e-13 kg/m³ at 600 km. It is fitted for 200-600 km
// and invalid below constants::min_altitude (100 km): the caller validates the altitude at the boundary, because
// the kernel is on the hot path and must not throw or allocate.
// Source: physics.md §4; Yu, Jin & Wen (2016), §2.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

#include "tether/kepler.hpp"

namespace tether::environment {

struct AtmosphereModel {
  double rho_r = 3.6e-10;  // reference density ρ_r [kg/m³]
  double mu_r = 0.1;       // scale-height gradient μ_r [-]
  double h_r = 200e3;      // reference altitude h_r [m]
  double H_r = 37.4e3;     // scale height at h_r [m]

  // Density at geometric altitude h [m] -> [kg/m³].
  double density(double h) const noexcept;
};

// AtmosphereModel::density with its constants folded, for the hot path (once per node per
// RHS call). The exponent −(1 + 1/μ_r) is −11 for the paper's μ_r = 0.1: that case is five
// multiplications and a division, since std::pow (or a general power loop, with a branch per
// bit) costs more than the rest of the drag kernel; other exponents fall back to std::pow.
class DensityProfile {
 public:
  explicit DensityProfile(const AtmosphereModel& m)
      : rho_r_(m.rho_r), slope_(m.mu_r / m.H_r), h_r_(m.h_r), exponent_(-(1.0 + 1.0 / m.mu_r)) {}

  double operator()(double h) const noexcept {
    const double base = 1.0 + slope_ * (h - h_r_);
    if (exponent_ == -11.0) {
      const double b2 = base * base, b4 = b2 * b2, b8 = b4 * b4;
      return rho_r_ / (b8 * b2 * base);
    }
    return rho_r_ * std::pow(base, exponent_);
  }
  // d ln ρ_a / dh = −(1 + μ_r)/H(h), H(h) = H_r + μ_r (h − h_r) the local scale height [1/m].
  double log_slope(double h) const noexcept { return exponent_ * slope_ / (1.0 + slope_ * (h - h_r_)); }

 private:
  double rho_r_, slope_, h_r_, exponent_;
};

inline double AtmosphereModel::density(double h) const noexcept { return DensityProfile(*this)(h); }

// Velocity relative to the co-rotating atmosphere, v - ω_E k × r  [m/s].
inline Vec3 co_rotating_wind_velocity(const Vec3& r, const Vec3& v, double omega_e, const Vec3& k) noexcept {
  return v - omega_e * k.cross(r);
}

// Drag force -½ C_D ρ S |v_r| v_r [N]; quadratic in v_rel, opposite to it. drag_factor is
// its scalar part, -½ C_D ρ S |v_r| [kg/s], from the caller's |v_r| [m/s]: the model computes
// every node's factor in one vectorised pass.
inline double drag_factor(double speed, double rho, double cd, double area) noexcept {
  return -0.5 * cd * rho * area * speed;
}
inline Vec3 drag_force(const Vec3& v_rel, double rho, double cd, double area) noexcept {
  return drag_factor(v_rel.norm(), rho, cd, area) * v_rel;
}

// Derivatives of the drag force F_D = b v_r, b = drag_factor (−½ C_D ρ_a S |v_r|), from the
// caller's v_r, r̂, b and d ln ρ_a/dh [N/m, N s/m]:
//   ∂F/∂v = b (I + v̂_r v̂_rᵀ)                           (|v_r| v_r is homogeneous of degree 2)
//   ∂F/∂r = ∂F/∂v · (−ω_E [k×]) + (d ln ρ_a/dh) F r̂ᵀ     (the wind, then the density's altitude gradient)
// Both vanish with v_r (F is o(|v_r|) there).
struct DragJacobian {
  Eigen::Matrix3d position, velocity;
};
inline DragJacobian drag_jacobian(const Vec3& v_rel, const Vec3& r_hat, double factor, double log_slope,
                                  double omega_e, const Vec3& k) noexcept {
  const double speed2 = v_rel.squaredNorm();
  DragJacobian j;
  j.velocity = factor * Eigen::Matrix3d::Identity();
  if (speed2 > 0.0) j.velocity += (factor / speed2) * v_rel * v_rel.transpose();
  Eigen::Matrix3d k_cross;
  k_cross << 0.0, -k.z(), k.y(), k.z(), 0.0, -k.x(), -k.y(), k.x(), 0.0;
  j.position = -omega_e * j.velocity * k_cross + (log_slope * factor) * v_rel * r_hat.transpose();
  return j;
}

}  // namespace tether::environment
