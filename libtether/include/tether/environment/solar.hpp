#pragma once
// Solar radiation pressure and the cylindrical Earth shadow (physics.md §4, "Solar radiation pressure").
//
//   shadow:   r is dark  <=>  r·e_sun < 0  and  |r - (r·e_sun) e_sun| < R_E
//   plate:    F_s = -P_sun (1 + α_r) S e_sun                        (satellite, cos γ = 1)
//   element:  F_s = -P_sun (1 + α_r) d ℓ |sin β| e_sun,   ℓ |sin β| = |ℓ_vec × e_sun|
//
// symbol   unit    meaning
//   r      m       position (inertial, geocentric)
//   e_sun  -       unit vector from Earth toward the Sun (fixed in O-XYZ, physics.md §2)
//   R_E    m       Earth radius (shadow cylinder radius)
//   P_sun  N/m²    solar pressure constant (constants::solar_pressure)
//   α_r    -       reflectivity (0.3 tether, 0.5 satellites)
//   S      m²      plate area;  d  m  tether diameter;  ℓ_vec  m  segment vector, ℓ = |ℓ_vec|
//   β      rad     angle between the segment and e_sun
//   F_s    N       force
//
// The force kernels do not test for shadow: the model applies the mask once per node or
// segment (at the node, or at the segment centre) so the same mask also gates solar heating.
// A cylinder, not a cone, is used because it is the paper's model and the penumbra lasts only
// about 8 s per crossing of a 5500 s orbit at 350 km. The element form uses |ℓ_vec × e_sun|
// so that no division by ℓ is needed and a zero-length segment gives zero force.
// Source: physics.md §4; Yu, Jin & Wen (2016), §2; Montenbruck & Gill, Satellite Orbits, §3.4.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

#include "tether/kepler.hpp"

namespace tether::environment {

// Cylindrical shadow test; true when r is in Earth's shadow. The first form takes r's
// components in the Sun's frame, along = r·e_sun [m] and across2 = |r − along e_sun|² [m²]
// (the model computes them for all segment centres in one vectorised loop); it evaluates
// both comparisons, so that a loop of it compiles to selects.
inline bool in_cylindrical_shadow(double along, double across2, double re) noexcept {
  return (along < 0.0) & (across2 < re * re);
}
inline bool in_shadow(const Vec3& r, const Vec3& e_sun, double re) noexcept {
  const double along = r.dot(e_sun);
  return in_cylindrical_shadow(along, (r - along * e_sun).squaredNorm(), re);
}

// Continuous switching function for eclipse events [m]: negative exactly where in_shadow is
// true (for |r| > R_E), zero on the shadow cylinder. Dark side: |r_perp| - R_E; sunlit half-space:
// |r| - R_E, which equals |r_perp| - R_E on the terminator plane, so the function is continuous
// and a root finder on it locates entry and exit.
inline double shadow_function(const Vec3& r, const Vec3& e_sun, double re) noexcept {
  const double along = r.dot(e_sun);
  if (along >= 0.0) return r.norm() - re;
  return (r - along * e_sun).norm() - re;
}

// ℓ |sin β| = |segment × e_sun| [m]: the segment's length projected across the sunlight.
inline double sunlit_projected_length(const Vec3& segment, const Vec3& e_sun) noexcept {
  return segment.cross(e_sun).norm();
}

// ∂(ℓ|sin β|)/∂segment = (d − (d·e_sun) e_sun)/|d × e_sun| [-], from the caller's projected
// length; 0 where it is 0 (the cone's symmetric subgradient, which central differences also give).
inline Vec3 sunlit_projected_length_gradient(const Vec3& segment, const Vec3& e_sun, double projected) noexcept {
  if (!(projected > 0.0)) return Vec3::Zero();
  return (segment - segment.dot(e_sun) * e_sun) / projected;
}

// |sin β| [-], β = angle between the segment and e_sun; 0 for a zero-length segment.
inline double abs_sin_beta(const Vec3& segment, const Vec3& e_sun) noexcept {
  const double length = segment.norm();
  return length > 0.0 ? sunlit_projected_length(segment, e_sun) / length : 0.0;
}

// Component along e_sun of the SRP force on a Sun-facing plate of area S, -P_sun (1 + α_r) S
// [N], for callers that sum the forces per node first; and the force itself [N] (unmasked).
inline double solar_pressure_factor(double p_sun, double alpha_r, double area) noexcept {
  return -p_sun * (1.0 + alpha_r) * area;
}
inline Vec3 solar_pressure_plate(double p_sun, double alpha_r, double area, const Vec3& e_sun) noexcept {
  return solar_pressure_factor(p_sun, alpha_r, area) * e_sun;
}

// SRP force on a cylindrical tether element of diameter d spanning segment_vector [N] (unmasked).
inline Vec3 solar_pressure_element(double p_sun, double alpha_r, double diameter, const Vec3& segment_vector,
                                   const Vec3& e_sun) noexcept {
  return solar_pressure_plate(p_sun, alpha_r, diameter * sunlit_projected_length(segment_vector, e_sun), e_sun);
}

}  // namespace tether::environment
