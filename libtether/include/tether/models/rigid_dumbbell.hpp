#pragma once
// Rigid-dumbbell limit of the tethered system (physics.md §6): a rigid massless rod of
// length l between M (on a Kepler orbit, m_M ≫ m_S) and S, pitching in the orbit plane.
//
// The paper's form, with ' = d/dν (Beletsky's planar libration equation):
//     (1 + e cos ν) θ'' − 2 e sin ν (θ' + 1) + 3 sin θ cos θ = 0.
// Formulation chosen here: TIME is the independent variable, as in the other models, so that
// Lyapunov exponents come out in 1/s, the same integrator settings apply and the perigee
// section is the same function. With θ' = θ̇/ν̇, ν̇ = sqrt(μ/p³)(1 + e cos ν)² and
// ν̈ = −2(μ/p³) e sin ν (1 + e cos ν)³, the equation above is exactly
//     θ̈ = −ν̈ − 3 (μ/r0³) sin θ cos θ,        r0 = p/(1 + e cos ν),
// i.e. the inertial rod angle ψ = ν + θ obeys ψ̈ = −(3μ/r0³) sin θ cos θ (gravity-gradient
// torque). The multiplication by ν̇² and the use of ν̈/ν̇ = −2 sqrt(μ/p³) e sin ν (1+e cos ν)
// make the two forms identical, not approximately equal (tests/dynamics check it).
//
// State (same convention as ReducedModel): x = (θ, θ̇) [rad, rad/s] on a circular orbit,
// where ν = ν0 + n t; on an elliptic orbit ν [rad] is a third state, ν̇ = ν̇(ν).
// θ is the pitch of physics.md §2: θ = 0 is S straight below M, positive about the orbit
// normal (the sense of ν). Invariant on a circular orbit (ν̇ = n):
//     E = ½ θ̇² + (3/2) n² sin²θ      [1/s²]
// Equilibria on a circular orbit: θ = 0, π (centres, frequency sqrt(3) n) and θ = ±π/2
// (saddles, exponent ±sqrt(3) n); the flexible models approach these as EA → ∞ and l/r0 → 0.
#include <Eigen/Core>

#include "tether/case.hpp"
#include "tether/kepler.hpp"
#include "tether/system.hpp"

namespace tether {

class RigidDumbbell {
 public:
  struct Parameters {
    double mu;          // [m^3/s^2]
    KeplerOrbit orbit;  // orbit of M
    double length;      // l [m], only for the lateral displacement observable
    double nu0;         // true anomaly at t = 0 [rad]
  };

  explicit RigidDumbbell(const Parameters& p);
  static RigidDumbbell from_case(const Case& c);

  Eigen::Index dimension() const { return circular_ ? 2 : 3; }
  void operator()(const State& x, State& dxdt, double t) const;
  Matrix jacobian(const State& x, double t) const;
  // Perigee passage: upward zero crossings of sin ν (as ReducedModel).
  double section(const State& x, double t) const;
  double section_step_limit() const { return p_.orbit.quarter_turn_time(); }  // as ReducedModel

  double true_anomaly(const State& x, double t) const;
  double pitch(const State& x, double) const { return x[0]; }
  double pitch_rate(const State& x, double) const { return x[1]; }
  double out_of_plane(const State&, double) const { return 0.0; }
  double lateral(const State& x, double) const;                     // l sin θ [m]
  double longitudinal(const State&, double) const { return 0.0; }   // rigid rod

  // θ' = dθ/dν, the paper's variable, from the time-based state.
  double pitch_derivative_in_anomaly(const State& x, double t) const;
  State initial_state(double pitch0, double pitch_rate0) const;
  double energy(const State& x) const;  // the invariant E, circular orbits only
  double orbital_period() const { return p_.orbit.period(); }
  const Parameters& parameters() const { return p_; }

 private:
  double anomaly(const State& x, double t) const { return circular_ ? p_.nu0 + mean_motion_ * t : x[2]; }

  Parameters p_;
  bool circular_;
  double mean_motion_;
};

static_assert(System<RigidDumbbell> && HasJacobian<RigidDumbbell> && HasSectionStepLimit<RigidDumbbell>);

}  // namespace tether
