#pragma once
// The full model's forces as components (full_model.hpp; physics.md §3-4): gravity (point
// mass plus J2), the Kelvin-Voigt tension with its slack switch, air drag, solar pressure with
// the shadow, and heating with thermal expansion. FullModel holds one of each, a fixed set of
// types; the case's switches choose once per RHS call, not per node, which ones run.
//
// Each component owns
//   - its kernel: the pure functions of environment/, applied in loops over all nodes or
//     segments that the compiler vectorises (no second copy of a formula);
//   - its blocks of the exact Jacobian (JacobianBlocks, applied by FullModel);
//   - its energy term where it is conservative (gravity, tension);
//   - its switching functions where its force has a kink or a jump (slack, shadow);
//   - `keys`, the case keys it reads.
// The shared geometry (Geometry: positions, segment vectors, norms, natural lengths, sunlight)
// is filled once per call by the model, which also assembles the accelerations:
//   a_i = g_i + (tension + drag + solar pressure)_i / m_i,
// M's absolute, the others relative to M (full_model.hpp, "Encke-style").
// A new force is a new component: its kernel, blocks, switches and keys, and one line in each
// of FullModel's RHS, linearisation and switching lists.
//
// Index k in every per-segment array: segment k + 1, joining nodes k and k + 1 (0 = M).
#include <Eigen/Core>
#include <array>
#include <string_view>
#include <vector>

#include "tether/environment/atmosphere.hpp"
#include "tether/environment/heating.hpp"
#include "tether/system.hpp"

namespace tether::forces {

using Mat3 = Eigen::Matrix3d;
using NodeVectors = Eigen::Map<const Eigen::Matrix3Xd>;   // 3 × N, a node a column
using MutableNodeVectors = Eigen::Map<Eigen::Matrix3Xd>;

// One state's shared geometry (FullModel::measure), per thread.
struct Geometry {
  int nodes = 0;
  Vec3 mother_velocity;                 // v_M [m/s]
  const double* velocity = nullptr;     // the state's velocity block, 3 N: v_M, then ρ̇_i [m/s]
  const double* temperature = nullptr;  // T_j, segment_count values (heating only) [K]
  Eigen::Matrix3Xd r;                   // per node: inertial position [m]
  Eigen::ArrayXd r2, inv_r;             // per node: |r|² [m²], 1/|r| [1/m]
  Eigen::Matrix3Xd d, dv;               // per segment: lower − upper node [m], its rate [m/s]
  Eigen::ArrayXd ell, inv_ell, d_dot_dv;  // per segment: ℓ [m], 1/ℓ [1/m], d·ḋ [m²/s]
  const double* inv_natural = nullptr;  // per segment: 1/ℓ_e(T) [1/m]: the model's constants, or
                                        //   heated_inv_natural; valid during one call only
  Eigen::ArrayXd natural, heated_inv_natural;  // heating only, per segment: ℓ_e(T) [m], 1/ℓ_e(T) [1/m]
                                               //   (Heating::expand also sets inv_ell then)
  Eigen::ArrayXd projected, centre2;    // sunlight only, per segment: ℓ|sin β| (0 in shadow) [m], |r_c|² [m²]

  int segments() const { return nodes - 1; }
  Vec3 centre(int k) const { return 0.5 * (r.col(k) + r.col(k + 1)); }  // segment k + 1's centre [m]
  void resize(int node_count);
};

// The kernels' intermediate arrays, per thread beside a Geometry, so that an RHS call allocates
// nothing and looks up one thread-local object.
struct Scratch {
  Eigen::Matrix3Xd pull;           // per segment: the tension's force on its upper node [N]
  Eigen::Matrix3Xd wind;           // per node: velocity in the air [m/s]
  Eigen::ArrayXd speed, drag;      // per node: |v_r| [m/s], drag factor −½ C_D ρ_a S |v_r| [kg/s]
  Eigen::ArrayXd along_sun;        // per node: solar pressure along e_sun [N]
  Eigen::ArrayXd radial, axial;    // per node: gravity's coefficients [1/s², m/s²]
  void resize(int node_count);
};

// The optional kinds of derivative block (JacobianBlocks) a component fills. Every model has
// own_position (gravity), stiffness and damping (tension); a component declares the others as
// `static constexpr BlockKinds blocks`, and the model's pattern and product
// (full_model_jacobian.cpp) read a kind only when a switched-on component declares it, so a
// new force that fills existing kinds needs no change there.
struct BlockKinds {
  bool own_velocity = false;  // ∂A_i/∂V_i: forces that depend on the node's velocity
  bool light = false;         // ∂F_s/∂d: forces on a segment that depend on its direction
  bool temperature = false;   // the temperatures' rows and columns: thermal and heat_*
  BlockKinds operator|(const BlockKinds& o) const {
    return {own_velocity || o.own_velocity, light || o.light, temperature || o.temperature};
  }
};

// Derivative blocks of the forces, in absolute coordinates (full_model_jacobian.cpp maps them to
// the state's layout and holds their sparsity pattern). Each component fills its own. The
// shared ones are added to: own_position after Gravity sets it, own_velocity after
// FullModel::linearise zeroes it.
struct JacobianBlocks {
  std::vector<Mat3> own_position;  // per node: ∂A_i/∂X_i of gravity and drag [1/s²]
  std::vector<Mat3> own_velocity;  // per node: ∂A_i/∂V_i of drag [1/s]
  std::vector<Mat3> stiffness;     // per segment: ∂f/∂d of the pull f = P d/ℓ on its upper node [N/m]
  std::vector<Mat3> damping;       // per segment: ∂f/∂ḋ [N s/m]
  std::vector<Vec3> thermal;       // per segment: ∂f/∂T (expansion) [N/K]
  std::vector<Mat3> light;         // per segment: ∂F_s/∂d of its SRP force, half on each end node [N/m]
  std::vector<Vec3> heat_stretch;  // per segment: ∂Ṫ/∂d [K/(s m)]
  std::vector<Vec3> heat_centre;   // per segment: ∂Ṫ/∂r_c, r_c its centre [K/(s m)]
  std::vector<double> heat_self;   // per segment: ∂Ṫ/∂T [1/s]
  void resize(int node_count);
};

// A switching function: its sign changes where the force's branch does (FullModel::switches).
struct Switch {
  enum class Kind {
    slack,           // segment `element`: η − 1 (taut above 0; P jumps by EA α_d ℓ̇/ℓ_e across it)
    clamp,           // segment `element`: P/EA = (η − 1) + α_d ℓ̇/ℓ_e (pulls above 0; a switch only where η > 1)
    segment_shadow,  // segment `element`'s centre: solar.hpp shadow_function [m] (lit above 0)
    node_shadow,     // satellite node `element` (0 = M, n + 1 = S): the same [m]
  };
  Kind kind;
  int element;
  double value;
};

// Point-mass plus J2 gravity on every node (environment/gravity.hpp): g_i = radial_i r_i + axial_i k.
class Gravity {
 public:
  static constexpr std::array<std::string_view, 2> keys{"environment.j2", "orbit.inclination_deg"};
  Gravity(double mu, double earth_radius, bool j2, double j2_coefficient, const Vec3& spin_axis);
  void field(const Geometry& g, Scratch& s) const;  // s.radial, s.axial
  void linearise(const Geometry& g, JacobianBlocks& b) const;  // sets own_position
  // Potential energy [J]: the orbit's −m_tot μ/|r_M| and the rest, Σ m_i [V(r_i) − V(r_M)] (point
  // mass, without cancellation) plus Σ m_i V_J2(r_i). position: the state's position block.
  struct Potential {
    double orbit, internal;
  };
  Potential energy(NodeVectors position, const std::vector<double>& mass) const;
  const Vec3& spin_axis() const { return k_; }

 private:
  double mu_, re_, j2_coefficient_;
  bool j2_;
  Vec3 k_;
};

// Kelvin-Voigt tension, P = EA [(η − 1) + α_d ℓ̇/ℓ_e] if η > 1 and P > 0, else 0 (slack),
// η = ℓ/ℓ_e(T); it pulls each end of a taut segment toward the other.
class Tension {
 public:
  static constexpr std::array<std::string_view, 3> keys{"tether.youngs_modulus", "tether.area", "tether.damping"};
  Tension(double axial_stiffness, double damping) : EA_(axial_stiffness), alpha_(damping) {}
  // P [N] from ℓ, 1/ℓ, d·ḋ and 1/ℓ_e (divisions are the segment loop's costliest operations).
  double tension(double ell, double inv_ell, double d_dot_dv, double inv_natural) const;
  // The Kelvin-Voigt law before its switches, P = EA [(η − 1) + α_d ℓ̇/ℓ_e], from the strain
  // η − 1 and ℓ̇/ℓ_e [1/s].
  double kelvin_voigt(double strain, double rate) const { return EA_ * (strain + alpha_ * rate); }
  void set_forces(const Geometry& g, Scratch& s, MutableNodeVectors force) const;  // writes every node's force
  // stiffness, damping, and with heating (dℓ_e/dT per segment given) thermal.
  void linearise(const Geometry& g, const Eigen::ArrayXd* natural_slope, JacobianBlocks& b) const;
  double energy(const Geometry& g) const;  // Σ ½ EA ℓ_e (η − 1)² over taut segments [J]
  void switches(const Geometry& g, std::vector<Switch>& out) const;

 private:
  double EA_, alpha_;
};

// Drag on every node, F = −½ C_D ρ_a(h) S |v_r| v_r in the co-rotating atmosphere
// (environment/atmosphere.hpp); S is the satellites' frontal areas and d l_e for a bead.
class Drag {
 public:
  static constexpr std::array<std::string_view, 7> keys{
      "environment.drag",    "satellites.drag_coefficient", "tether.drag_coefficient", "satellites.mother_area",
      "satellites.sub_area", "tether.diameter",             "orbit.inclination_deg"};  // (the wind's spin axis)
  Drag(const environment::AtmosphereModel& atmosphere, double earth_radius, double earth_rotation,
       const Vec3& spin_axis, Eigen::ArrayXd area, Eigen::ArrayXd coefficient);
  void add_forces(const Geometry& g, Scratch& s, MutableNodeVectors force) const;
  static constexpr BlockKinds blocks{.own_velocity = true};
  void linearise(const Geometry& g, const Eigen::ArrayXd& inverse_mass, JacobianBlocks& b) const;  // adds to own_*

 private:
  environment::DensityProfile density_;
  double re_, omega_e_;
  Vec3 k_;
  Eigen::ArrayXd area_, coefficient_;  // per node: S [m²], C_D [-]
};

// The sunlight geometry that solar pressure and heating share (solar.hpp): the cylindrical
// shadow at each segment's centre and the segment's length across the light, |d × e_sun|.
class Sunlight {
 public:
  static constexpr std::array<std::string_view, 1> keys{"orbit.sun_angle_deg"};
  Sunlight(const Vec3& sun_direction, double earth_radius);
  void measure(Geometry& g) const;  // fills projected and centre2
  void switches(const Geometry& g, std::vector<Switch>& out) const;  // the segment centres' shadow

 private:
  Vec3 sun_;
  Eigen::Matrix<double, 3, 2> across_;  // unit u1, u2 completing e_sun to an orthonormal basis
  double re_;
};

// Solar pressure: each lit segment's force on the area d ℓ|sin β|, half to each end node, and
// the lit satellites' plates (solar.hpp).
class SolarPressure {
 public:
  static constexpr std::array<std::string_view, 7> keys{
      "environment.solar_pressure", "satellites.mother_sun_area", "satellites.sub_sun_area", "satellites.reflectivity",
      "tether.reflectivity",        "tether.diameter",            "orbit.sun_angle_deg"};
  // e_sun (unit), R_E [m], P_sun [N/m²], α_r of the satellites and the tether [-], d [m],
  // the sun-facing areas S_M, S_S [m²].
  SolarPressure(const Vec3& sun_direction, double earth_radius, double pressure, double satellite_reflectivity,
                double tether_reflectivity, double diameter, double mother_area, double sub_area);
  void add_forces(const Geometry& g, Scratch& s, MutableNodeVectors force) const;
  static constexpr BlockKinds blocks{.light = true};
  void linearise(const Geometry& g, JacobianBlocks& b) const;  // light
  void switches(const Geometry& g, std::vector<Switch>& out) const;  // the satellites' shadow

 private:
  Vec3 sun_;
  double re_, element_factor_, mother_factor_, sub_factor_;  // −P_sun (1 + α_r) × d, S_M, S_S
};

// Heating (environment/heating.hpp): c_t m_j Ṫ_j = φ_s + φ_e − φ_t per segment, and the
// natural lengths' thermal expansion ℓ_e(T) that the tension sees.
class Heating {
 public:
  static constexpr std::array<std::string_view, 10> keys{
      "environment.heating",        "tether.solar_absorptivity",    "tether.ir_absorptivity",
      "tether.emissivity",          "tether.heat_capacity",         "tether.expansion_coefficient",
      "tether.reference_temperature", "tether.diameter",            "tether.linear_density",
      "orbit.sun_angle_deg"};
  // The thermal parameters, I_s [W/m²], T_e [K], e_sun (unit), R_E [m], the segments' natural
  // lengths at T_st [m] and ρ [kg/m] (the segment masses ρ ℓ_e,0).
  Heating(const environment::ThermalParameters& thermal, double solar_flux, double earth_temperature,
          const Vec3& sun_direction, double earth_radius, const Eigen::ArrayXd& reference_length,
          double linear_density);
  // ℓ_e(T) and 1/ℓ_e(T) from the reference natural lengths, and the one division for two:
  // q = 1/(ℓ ℓ_e) gives 1/ℓ = ℓ_e q and 1/ℓ_e = ℓ q (g.ell must be set).
  void expand(Geometry& g) const;
  const Eigen::ArrayXd& natural_slope() const { return slope_; }  // dℓ_e/dT = α_l ℓ_e,0 [m/K]
  void rates(const Geometry& g, double* rate) const;  // Ṫ_j [K/s]
  static constexpr BlockKinds blocks{.temperature = true};  // with Tension's thermal
  void linearise(const Geometry& g, JacobianBlocks& b) const;  // heat_stretch, heat_centre, heat_self

 private:
  environment::ThermalParameters thermal_;
  environment::HeatingCoefficients heat_;
  Vec3 sun_;
  double re_;
  Eigen::ArrayXd reference_length_, slope_;  // per segment: ℓ_e,0 at T_st [m], dℓ_e/dT [m/K]
  Eigen::ArrayXd inverse_heat_capacity_;     // per segment, 1/(c_t m_j) [K/J]
};

}  // namespace tether::forces
