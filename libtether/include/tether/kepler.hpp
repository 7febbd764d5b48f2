#pragma once
// Two-body (Kepler) orbit utilities, SI units.
//
// Orbit-plane convention (physics.md §2): the inertial frame O-XYZ has X toward the
// ascending node and Z along the orbit normal, so the orbit lies in the XY plane and the
// argument of latitude is u = ω + ν, measured from X.
//   r  = p / (1 + e cos ν),            p = a (1 - e²) = r_p (1 + e)
//   ν̇  = sqrt(μ/p³) (1 + e cos ν)²
//   ν̈  = -2 (μ/p³) e sin ν (1 + e cos ν)³
//   v  = sqrt(μ/p) (-sin u - e sin ω, cos u + e cos ω, 0)
// Kepler's equation M = E - e sin E is solved by Newton iteration.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <concepts>

#include "tether/lanes.hpp"
#include "tether/sin_cos.hpp"

namespace tether {

using Vec3 = Eigen::Vector3d;

struct CartesianState {
  Vec3 position;  // [m]
  Vec3 velocity;  // [m/s]
};

struct OrbitalElements {
  double semi_major_axis;   // a [m] (negative for hyperbolic)
  double eccentricity;      // e [-]
  double inclination;       // i [rad], relative to the XY plane
  double raan;              // Ω [rad]
  double arg_perigee;       // ω [rad]; for e = 0 the node line is used (ω = 0)
  double true_anomaly;      // ν [rad] in [0, 2π)
  double arg_latitude;      // u = ω + ν [rad] in [0, 2π)
};

// Planar Kepler orbit with semi-latus rectum p, eccentricity e and argument of perigee ω in the XY plane.
struct KeplerOrbit {
  double mu;     // [m^3/s^2]
  double p;      // semi-latus rectum [m]
  double e;      // eccentricity [-], 0 <= e < 1
  double omega;  // argument of perigee [rad]

  static KeplerOrbit from_perigee(double mu, double perigee_radius, double e, double arg_perigee);

  double radius(double nu) const;                 // r(ν) [m]
  double nu_dot(double nu) const;                 // ν̇ [rad/s]
  double nu_ddot(double nu) const;                // ν̈ [rad/s²]
  double period() const;                          // 2π sqrt(a³/μ) [s]
  double mean_motion() const;                     // sqrt(μ/a³) [rad/s]
  CartesianState state(double nu) const;          // position and velocity at ν
  double true_anomaly_at(double t, double nu0) const;  // ν(t) from ν(0) = ν0, via Kepler's equation
  // (π/2)/ν̇(0) [s]: ν advances by at most a quarter turn in this time (ν̇ peaks at perigee).
  double quarter_turn_time() const;
};

// r, ν̇, ν̈ and μ/r² at ν from one sine and one cosine (sin_cos.hpp: inline, within one ulp of
// 1 of std::sin and std::cos), with the orbit's constants folded in once (the reduced model's
// hot path: no division besides p / w, no square root, no library call).
// T is double, or Lanes (lanes.hpp): four orbits' values at once, one per lane.
template <class T>
class BasicAnomalyRates {
 public:
  struct Values {
    T radius;      // r [m]
    T nu_dot;      // ν̇ [rad/s]
    T nu_ddot;     // ν̈ [rad/s²]
    T mu_over_r2;  // μ/r² = (μ/p²) w² [m/s²]
  };
  explicit BasicAnomalyRates(const KeplerOrbit& o)
    requires std::same_as<T, double>
      : p_(o.p), e_(o.e), n_(std::sqrt(o.mu / (o.p * o.p * o.p))), mu_p2_(o.mu / (o.p * o.p)) {}
  // Lane i holds orbit i's constants.
  explicit BasicAnomalyRates(const std::array<const BasicAnomalyRates<double>*, lane_count>& orbits)
    requires std::same_as<T, Lanes>
  {
    for (int i = 0; i < lane_count; ++i) {
      p_[i] = orbits[i]->p_;
      e_[i] = orbits[i]->e_;
      n_[i] = orbits[i]->n_;
      mu_p2_[i] = orbits[i]->mu_p2_;
    }
  }
  Values operator()(const T& nu) const {
    const BasicSinCos<T> t = sin_cos(nu);  // inline: glibc's sincos call was 22% of the reduced Fig. 14 sweep
    const T w = 1.0 + e_ * t.cos;
    const T w2 = w * w;
    return {p_ / w, n_ * w2, -2.0 * n_ * n_ * e_ * t.sin * w2 * w, mu_p2_ * w2};
  }

 private:
  template <class>
  friend class BasicAnomalyRates;
  T p_, e_, n_, mu_p2_;  // p [m], e, sqrt(μ/p³) [rad/s], μ/p² [m/s²]
};
using AnomalyRates = BasicAnomalyRates<double>;

// Solves M = E - e sin E for the eccentric anomaly E (0 <= e < 1), to machine precision.
double solve_kepler(double mean_anomaly, double e);
double true_from_eccentric(double eccentric_anomaly, double e);
double eccentric_from_true(double true_anomaly, double e);

// Osculating elements of (r, v) about a body of parameter mu.
OrbitalElements osculating_elements(const Vec3& r, const Vec3& v, double mu);

}  // namespace tether
