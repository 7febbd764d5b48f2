#pragma once
// Relative equilibria of the full n-node model and its linearisation in the rotating frame
// (physics.md §3 and §6, extended beyond the paper's two-DOF analysis).
//
// Rotating frame. On a circular orbit a relative equilibrium is a configuration at rest
// in the frame that turns at the rate Ω about the orbit normal Ẑ. `RotatingFrame` is a
// System whose state has FullModel's layout (r_M, ρ_1..ρ_{n+1} | v, ρ̇ ...), with every
// velocity measured in the rotating frame. Frames coincide at t = 0, so positions are
// shared and
//     v_inertial = v_rot + Ω × r                       (r = r_M, or ρ_i for the others)
//     v̇_rot      = a(r, v_rot + Ω × r) − 2 Ω × v_rot − Ω × (Ω × r)
// where a is FullModel's acceleration at t = 0 (M absolute, the others relative to M; the
// frame terms are linear in r, so they apply to relative coordinates unchanged). M is a
// state like the beads, so the spectrum also holds the neutral modes of the system's own
// orbit: the along-track drift (a defective zero pair), the radial epicycle and the
// out-of-plane tilt (±iΩ).
//
// Static problem (`FullStaticProblem`). Unknowns u = (Ω r_M [m/s], x_1, y_1, ..., x_{n+1},
// y_{n+1} [m]): the in-plane offsets ρ_i of the nodes in the orbital frame o-xyz of M, with
// M held at r_M = r_p ŷ (its rotation angle is a symmetry). Residuals, 2n + 3 of them
// [m/s²]: M's radial acceleration and every node's in-plane acceleration relative to M,
// all in the rotating frame at rest,
//     a_i = Ω² R_i + g(R_i) + F_i / m_i,   F_i = tension forces,  R_i = r_M + ρ_i.
// M's along-track balance is not a separate equation: central gravity and internal forces
// exert no torque about the Earth's centre, so Σ m_i a_i·(Ẑ × R_i) ≡ 0 implies it.
// The static problem uses the elastic law on both sides of η = 1, P = EA (η − 1), so it is
// smooth; a root with every P ≥ 0 is a relative equilibrium of the tension-only model.
//
// The along-orbit equilibria have P = 0 in every segment: a node at rest in the rotating
// frame feels only radial forces (gravity and centrifugal), so the tension's along-track
// component, constant along the chain, must vanish at S. They are beads at rest on M's
// circular orbit at exactly their natural spacing, the full-model counterpart of the
// reduced model's "S on M's orbit at exactly the unstretched length".
//
// Linearisation. `RotatingFrame::jacobian` is FullModel's exact Jacobian (one Jacobian in the
// codebase) carried into the rotating frame, so it holds every environment term the model has
// switched on. At a segment with P = 0 the tension-only law has a kink; FullModel::jacobian
// takes the taut branch within 1e-9 of it, the physically relevant side for a tether that is
// straight and just taut (the along-orbit equilibria, where every P = 0).
//
// Mode identification (`identify_mode`). From an eigenvector's position part: an orbit
// mode moves M more than any node moves relative to M; otherwise the mass-weighted
// displacement of the nodes relative to M is split into components along the tether
// (ê = ρ_S/|ρ_S|), across it in the orbit plane (Ẑ × ê) and out of the plane (Ẑ). The
// largest of the three names the family (longitudinal, in-plane lateral, out-of-plane
// lateral); a lateral mode whose shape correlates above 0.9 with the rigid rotation of the
// tether about M is the pitch (in-plane) or roll (out-of-plane) libration, otherwise a
// lateral string mode. `order` is 1 + the number of sign changes of the dominant component
// along the chain.
#include <Eigen/Core>
#include <complex>
#include <string_view>

#include "tether/models/full_model.hpp"
#include "tether/system.hpp"

namespace tether {

class RotatingFrame {
 public:
  RotatingFrame(const FullModel& model, double rate);

  Eigen::Index dimension() const { return model_.dimension(); }
  void operator()(const State& x, State& dxdt, double t) const;
  Matrix jacobian(const State& x, double t) const;

  State to_inertial(const State& x_rot) const;    // at t = 0
  State from_inertial(const State& x_inertial) const;
  const FullModel& model() const { return model_; }
  double rate() const { return rate_; }  // Ω [rad/s]

 private:
  Vec3 omega() const { return Vec3(0.0, 0.0, rate_); }
  FullModel model_;
  double rate_;
};

static_assert(System<RotatingFrame> && HasJacobian<RotatingFrame>);

class FullStaticProblem {
 public:
  explicit FullStaticProblem(const FullModel& model);

  Eigen::Index dimension() const { return 2 * model_.node_count() - 1; }
  void operator()(const State& u, State& residual, double t) const;

  // The straight tether at pitch θ with S at `distance` from M, every segment stretched
  // alike, rotating at `rate`: a Newton seed.
  State seed(double pitch, double distance, double rate) const;
  double rate(const State& u) const { return u[0] / mother_radius_; }
  RotatingFrame system_at(const State& u) const { return RotatingFrame(model_, rate(u)); }
  State state_at(const State& u) const;  // the rotating-frame state: positions, zero velocities
  // Tensions P_j [N] of the elastic law at u (negative when compressed).
  Eigen::VectorXd tensions(const State& u) const;
  const FullModel& model() const { return model_; }
  // Round-off scale of the residual [m/s²]: ε (μ/r_M² + l max_i Σ_j∈i EA/(ℓ_e,j m_i)), the
  // acceleration that position round-off ε|ρ| ≤ ε l produces through the stiffest node.
  double rounding_scale() const;
  Vec3 radial() const { return up_; }          // ŷ of o-xyz at M
  Vec3 along() const { return back_; }         // x̂ of o-xyz at M
  double mother_radius() const { return mother_radius_; }

 private:
  Vec3 offset(const State& u, int node) const;  // ρ_i in the inertial (= rotating at t = 0) frame
  FullModel model_;
  double mother_radius_;
  Vec3 up_, back_;
};

static_assert(System<FullStaticProblem>);

enum class ModeKind {
  orbit,                // motion of the system's orbit (M moves with the whole tether)
  pitch,                // in-plane libration of the tether as a whole
  roll,                 // out-of-plane libration of the tether as a whole
  longitudinal,         // stretching along the tether
  lateral_in_plane,     // in-plane string mode
  lateral_out_of_plane, // out-of-plane string mode
};

std::string_view to_string(ModeKind k);

struct ModeShape {
  ModeKind kind = ModeKind::orbit;
  int order = 1;                // 1 + sign changes of the dominant component along the chain
  double axial = 0.0;           // mass-weighted fractions of the displacement relative to M
  double in_plane = 0.0;        //   ... across the tether in the orbit plane
  double out_of_plane = 0.0;    //   ... out of the orbit plane
  double rigidity = 0.0;        // correlation with the rigid rotation of the dominant family
  double sub_fraction = 0.0;    // share of S in the mass-weighted displacement
};

// x_rot: the equilibrium in RotatingFrame coordinates; vector: an eigenvector of its Jacobian.
ModeShape identify_mode(const FullModel& model, const State& x_rot, const Eigen::VectorXcd& vector);

}  // namespace tether
