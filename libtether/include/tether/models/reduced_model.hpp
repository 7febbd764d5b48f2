#pragma once
// Reduced two-degree-of-freedom model (the paper's §3; physics.md §6).
//
// A massless linear-elastic tether holds the sub-satellite S at (x, y) in the orbital
// frame o-xyz of M (y zenith, z orbit normal, x = y × z); M follows a Kepler orbit and
// the Earth sits at (0, −r0). Per unit mass of S:
//   ẍ = −μ x / D³      + ν̇² x + ν̈ y + 2 ν̇ ẏ − k (s − l) x / s
//   ÿ = −μ (y + r0)/D³ + ν̇² y − ν̈ x − 2 ν̇ ẋ + μ / r0² − k (s − l) y / s
// with D = sqrt(x² + (y + r0)²), s = sqrt(x² + y²), k = EA / (l m_S) [1/s²], and
// r0, ν̇, ν̈ from the Kepler orbit (kepler.hpp). The spring is two-sided as in the
// paper, or tension-only (no force when s < l).
//
// State q = (x, ẋ, y, ẏ) [m, m/s] on a circular orbit, where ν = ν0 + n t; on an
// elliptic orbit ν [rad] is a fifth state, so time stays the independent variable.
// Invariant: on a circular orbit (ν̇ = n, ν̈ = 0) the Jacobi integral
//   C = ½(ẋ² + ẏ²) − μ/D − ½ n² (x² + y²) − (μ/r0²) y + U(s),   U = ½ k (s − l)²
// (U = 0 while slack, tension-only) is conserved.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>

#include "tether/case.hpp"
#include "tether/kepler.hpp"
#include "tether/lanes.hpp"
#include "tether/system.hpp"

namespace tether {

class ReducedModel {
 public:
  struct Parameters {
    double mu;          // [m^3/s^2]
    KeplerOrbit orbit;  // orbit of M
    double length;      // l [m]
    double stiffness;   // k = EA / (l m_S) [1/s^2]
    SpringLaw spring;
    double nu0;         // true anomaly at t = 0 [rad]
  };

  explicit ReducedModel(const Parameters& p);
  static ReducedModel from_case(const Case& c);

  Eigen::Index dimension() const { return circular_ ? 4 : 5; }
  void operator()(const State& q, State& dqdt, double t) const;
  Matrix jacobian(const State& q, double t) const;
  // J·V for an n×k block V without forming J (system.hpp's HasJacobianProduct): J has nine
  // entries besides its two ones, computed once per call and applied to each column, with no
  // allocation. The tangent flow (Lyapunov spectra, chaos indicators) uses it.
  void jacobian_product(const State& q, double t, const Eigen::Ref<const Matrix>& v, Eigen::Ref<Matrix> jv) const;
  // Perigee passage: upward zero crossings of sin ν.
  double section(const State& q, double t) const;
  // Zeros of sin ν lie π apart, and a step of a quarter turn of ν holds at most one
  // (system.hpp's HasSectionStepLimit).
  double section_step_limit() const { return p_.orbit.quarter_turn_time(); }

  // Observables (physics.md §2): θ = atan2(x, −y), θ̇ in the orbital frame, and so on.
  double true_anomaly(const State& q, double t) const;
  double pitch(const State& q, double t) const;
  double pitch_rate(const State& q, double t) const;
  double out_of_plane(const State&, double) const { return 0.0; }
  double lateral(const State& q, double t) const;
  double longitudinal(const State& q, double t) const;
  double tension(const State& q, double t) const;  // [N per kg of S]

  // The static stretch s0 on the local vertical (θ = 0) at perigee, with ν̇ of perigee.
  double equilibrium_distance() const { return s0_; }
  // S at distance s0 along pitch θ0, with pitch rate θ̇0, zero otherwise (in the orbital frame).
  State initial_state(double pitch0, double pitch_rate0) const;
  double jacobi_constant(const State& q) const;  // circular orbits only
  double orbital_period() const { return p_.orbit.period(); }
  const Parameters& parameters() const { return p_; }

 private:
  struct Frame {
    double nu, r0, nu_dot, nu_ddot, mu_over_r2;
  };
  Frame frame(const State& q, double t) const;
  // The entries of J besides J(0, 1) = J(2, 3) = 1; the column of ν (index 4) only on an
  // elliptic orbit.
  struct JacobianEntries {
    double j10, j12, j13, j14, j30, j31, j32, j34, j44;
  };
  JacobianEntries jacobian_entries(const State& q, double t) const;
  double radial_force(double s) const;  // k (s − l) or 0 when slack under tension_only

  friend class ReducedModelLanes;
  // The RHS given the frame, for one state (T = double) or four (T = Lanes).
  template <class T>
  struct FrameRates {
    T r0, nu_dot, nu_ddot, mu_over_r2;
  };
  template <class T, class Q, class D>
  static void motion(const Q& q, const FrameRates<T>& f, const T& mu, const T& stiffness, const T& length,
                     bool tension_only, D& dqdt);

  Parameters p_;
  AnomalyRates rates_;
  AnomalyRates::Values circle_;  // the frame's constants when the orbit is circular (ν̇ = n)
  bool circular_;
  double mean_motion_;  // sqrt(μ/p³) [rad/s], p the orbit's semi-latus rectum
  double s0_ = 0.0;
};

// Inline, so that frame() and radial_force() fold into the stepper's loop: −7% on the Fig. 14
// sweep (results/BENCHMARKS.md).
inline ReducedModel::Frame ReducedModel::frame(const State& q, double t) const {
  const double nu = circular_ ? p_.nu0 + circle_.nu_dot * t : q[4];
  if (circular_) return {nu, circle_.radius, circle_.nu_dot, 0.0, circle_.mu_over_r2};  // no trigonometry
  const AnomalyRates::Values r = rates_(nu);
  return {nu, r.radius, r.nu_dot, r.nu_ddot, r.mu_over_r2};
}

inline double ReducedModel::radial_force(double s) const {
  if (p_.spring == SpringLaw::tension_only && s < p_.length) return 0.0;
  return p_.stiffness * (s - p_.length);
}

template <class T, class Q, class D>
inline void ReducedModel::motion(const Q& q, const FrameRates<T>& f, const T& mu, const T& stiffness, const T& length,
                                 bool tension_only, D& dqdt) {
  const T x = q[0], vx = q[1], y = q[2], vy = q[3];
  const T Y = y + f.r0;
  const T D2 = x * x + Y * Y;
  const T g = mu / (D2 * lane_sqrt(D2));
  const T s = lane_sqrt(x * x + y * y);  // not hypot: |x|, |y| << 1e150, and hypot is a slow call
  T force = stiffness * (s - length);    // radial_force()
  if (tension_only) force = lane_select(s < length, T{} + 0.0, force);
  const T spring = force / s;
  const T w2 = f.nu_dot * f.nu_dot;
  dqdt[0] = vx;
  // Gravity last: its square root and division are the RHS's longest chain, and the
  // steppers' stages wait on it (results/BENCHMARKS.md, "Latency, not instructions").
  dqdt[1] = (w2 * x + f.nu_ddot * y + 2.0 * f.nu_dot * vy - spring * x) - g * x;
  dqdt[2] = vy;
  dqdt[3] = (w2 * y - f.nu_ddot * x - 2.0 * f.nu_dot * vx + f.mu_over_r2 - spring * y) - g * Y;
}

inline void ReducedModel::operator()(const State& q, State& dqdt, double t) const {
  const Frame f = frame(q, t);
  motion(q, FrameRates<double>{f.r0, f.nu_dot, f.nu_ddot, f.mu_over_r2}, p_.mu, p_.stiffness, p_.length,
         p_.spring == SpringLaw::tension_only, dqdt);
  if (!circular_) dqdt[4] = f.nu_dot;
}

// Four reduced models on elliptic orbits, one per lane (lanes.hpp), with the same spring law:
// the lane sweep of `tether bifurcation` (analysis/orbit_diagram_lanes.hpp). State component
// c of model i is q[c][i], in the order of ReducedModel's state (x, ẋ, y, ẏ, ν); each lane
// gets the bits that ReducedModel::operator() gives it.
class ReducedModelLanes {
 public:
  static constexpr int dimension = 5;
  // Throws std::invalid_argument for a circular orbit (its ν is not a state) or mixed spring laws.
  explicit ReducedModelLanes(const std::array<const ReducedModel*, lane_count>& models);
  void operator()(const Lanes* q, Lanes* dqdt) const {  // autonomous: ν is a state
    const BasicAnomalyRates<Lanes>::Values r = rates_(q[4]);
    ReducedModel::motion(q, ReducedModel::FrameRates<Lanes>{r.radius, r.nu_dot, r.nu_ddot, r.mu_over_r2}, mu_,
                         stiffness_, length_, tension_only_, dqdt);
    dqdt[4] = r.nu_dot;
  }

 private:
  static std::array<const AnomalyRates*, lane_count> rates_of(const std::array<const ReducedModel*, lane_count>& models);
  BasicAnomalyRates<Lanes> rates_;
  Lanes mu_, stiffness_, length_;
  bool tension_only_;
};

static_assert(System<ReducedModel> && HasJacobian<ReducedModel> && HasJacobianProduct<ReducedModel> &&
              HasSectionStepLimit<ReducedModel>);

}  // namespace tether
