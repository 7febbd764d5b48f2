#pragma once
// Full n-node lumped-mass model of a flexible tethered satellite system
// (the paper's §2; physics.md §3-4).
//
// Nodes: 0 is the mother satellite M (m_M), 1..n are tether beads (m_e = ρ l/n) at the
// element centres, n+1 is the sub-satellite S (m_S). Segment j = 1..n+1 joins nodes
// j−1 and j, with natural lengths l_e/2, l_e, ..., l_e, l_e/2 (l_e = l/n), so they add to l.
// Each node obeys m_i r̈_i = m_i g(r_i) + P_i + F_D,i + F_s,i. Kelvin-Voigt tension:
//   η = ℓ/ℓ_e(T),  P = EA [(η − 1) + α_d ℓ̇/ℓ_e]   if η > 1 and P > 0, else 0 (slack).
//
// Precision (Encke-style): the state holds M's inertial position and velocity, and every
// other node *relative to M*. Absolute coordinates are ~6.7e6 m while stretches are
// tenths of a metre; with relative coordinates the error control sees the tether's own
// scale. Layout, with N = n + 2 nodes:
//   x = [ r_M, ρ_1 .. ρ_{n+1} | v_M, ρ̇_1 .. ρ̇_{n+1} | T_1 .. T_{n+1} (heating only) ]
//   (3N positions [m], 3N velocities [m/s], n+1 segment temperatures [K]).
// Orbital frame o-xyz at M: y = r̂_M, z = ĥ_M, x = y × z; pitch θ = atan2(ρ_x, −ρ_y).
//
// Space environment (physics.md §4), each switched on in Environment:
//   J2 gravity on every node; drag on M, S (satellite areas) and beads (S = d l_e);
//   solar pressure on lit satellites and on lit segments (split half to each end node);
//   heating: segment temperature states and thermal expansion of the natural lengths.
// Each force is a component (full_model_forces.hpp) with its kernel, Jacobian blocks, energy
// term, switching functions and case keys. The RHS (full_model.cpp) measures the shared
// geometry once, in vectorised passes over nodes and segments (squared norms, then the square
// roots and divisions), lets each switched-on component add its forces, and assembles the
// accelerations once.
#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SparseCore>
#include <array>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "tether/case.hpp"
#include "tether/environment/atmosphere.hpp"
#include "tether/environment/heating.hpp"
#include "tether/kepler.hpp"
#include "tether/models/full_model_forces.hpp"
#include "tether/system.hpp"

namespace tether {

class FullModel {
 public:
  struct Parameters {
    int beads;               // n
    double mu;               // [m^3/s^2]
    double earth_radius;     // [m]
    double mother_mass;      // m_M [kg]
    double sub_mass;         // m_S [kg]
    double linear_density;   // ρ [kg/m]
    double length;           // l [m]
    double axial_stiffness;  // EA [N]
    double damping;          // α_d [s]
    KeplerOrbit orbit;       // M's initial osculating orbit (perigee at t = 0)
  };

  // Every value is read by the constructor or the RHS whatever the switches, so each has a
  // default (zero for the environment's strengths); from_case fills them from a case.
  struct Environment {
    bool j2 = false, drag = false, solar_pressure = false, heating = false;
    double j2_coefficient = 0.0;                                    // J2 [-]
    Vec3 spin_axis = Vec3::UnitZ();                                 // k, unit [-]
    double earth_rotation = 0.0;                                    // ω_E [rad/s] (0: non-rotating atmosphere)
    environment::AtmosphereModel atmosphere;
    double satellite_drag_coefficient = 0.0, tether_drag_coefficient = 0.0;  // C_D [-]
    double mother_area = 0.0, sub_area = 0.0;                       // frontal (drag) areas S_M, S_S [m^2]
    double mother_sun_area = 0.0, sub_sun_area = 0.0;               // sun-facing (solar pressure) areas [m^2]
    Vec3 sun_direction = Vec3::UnitX();                             // e_sun, unit, from Earth toward the Sun [-]
    double solar_pressure_constant = 0.0;                           // P_sun [N/m^2]
    double satellite_reflectivity = 0.0, tether_reflectivity = 0.0;  // α_r [-]
    environment::ThermalParameters thermal;  // includes the diameter d used by drag and SRP
    double solar_flux = 0.0, earth_temperature = 0.0;               // I_s [W/m^2], T_e [K]
    static Environment from_case(const Case& c);  // all switched as the case says
  };

  explicit FullModel(const Parameters& p, const Environment& env);
  static FullModel from_case(const Case& c);
  // The case keys the model reads itself; its force components list theirs (forces::*::keys).
  static constexpr std::array<std::string_view, 8> keys{
      "model.nodes",         "tether.length",      "tether.linear_density", "satellites.mother_mass",
      "satellites.sub_mass", "orbit.perigee_altitude", "orbit.eccentricity", "orbit.arg_perigee"};

  // --- the system interface --------------------------------------------------------
  Eigen::Index dimension() const { return 6 * node_count() + (env_.heating ? segment_count() : 0); }
  void operator()(const State& x, State& dxdt, double t) const;
  // Perigee passage: upward zero crossings of sin(u − ω), u = M's argument of latitude.
  double section(const State& x, double t) const;
  // A quarter turn of the Kepler orbit's ν: J2, drag and the tether change M's angular rate by
  // far less than the factor 2 left to the π between zeros (system.hpp's HasSectionStepLimit).
  double section_step_limit() const { return p_.orbit.quarter_turn_time(); }
  std::string check_state(const State& x, double t) const;
  // The eigenvalues of J at the reference state, initial_state(0, 0) at t = 0 (the taut tether
  // hanging along the local vertical), whose stiffest modes, the tether's axial ones (−4 ± 12i
  // at n = 20, −25 ± 19i at n = 50), bound an explicit step (HasReferenceSpectrum, system.hpp).
  // A dense eigenvalue problem of size dimension(), solved at the first call and shared by
  // the model's copies: 4 ms at n = 20, 0.03 s at n = 50, 0.2 s at n = 100 (AMD EPYC). Throws
  // std::runtime_error if the eigenvalue iteration fails to converge.
  const Eigen::VectorXcd& reference_spectrum() const;

  // --- exact linearisation (full_model_jacobian.cpp) ----------------------------------
  // J = ∂f/∂x with every term of the RHS: point and J2 gravity gradients; the Kelvin-Voigt
  // tension's stiffness, its damping (velocity block) and, with heating, its dependence on the
  // temperatures through ℓ_e(T); drag with the co-rotating wind and the density's altitude
  // gradient; solar pressure on lit elements; the heat flows' T⁴ terms, view factor and
  // projected length. The RHS is not smooth on the switching surfaces (switches()): it is
  // kinked where a segment goes slack at rest or where P reaches 0, and it jumps where a
  // segment passes η = 1 while it stretches (the damping term, EA α_d ℓ̇/ℓ_e) and at the
  // shadow's edge. J is the derivative of the branch active at x; the jumps are events, not
  // part of J. Within 1e-9 of the slack surface
  // (strain and Kelvin-Voigt P/EA both ≥ −1e-9) J takes the taut branch, the one-sided
  // derivative of a tether that is straight and just taut (the along-orbit equilibria).
  //
  // Sparsity (node i's position block p_i and velocity block v_i, 3 rows each; T_j one row;
  // segment j joins nodes j−1 and j; "near i" = nodes i−1, i, i+1 that are tether nodes ≥ 1):
  //   ṗ_i rows:  v_i (the identity: 3 entries)
  //   v̇_i rows:  p_0 (gravity, for every i); p near i and v near i (tension, own gravity);
  //              for i ≥ 1 also p_1, v_1 (M's own acceleration, subtracted, depends on ρ_1);
  //              with drag v_0 and v_i; with heating T_i, T_{i+1} (and T_1 for i ≥ 1)
  //   Ṫ_j rows:  p_0, p_{j−1}, p_j (segment vector and centre) and T_j (heating only)
  // i.e. block-banded along the tether plus the dense coupling through M (node 0 and node 1).
  // `jacobian_pattern` is that structure for this model's switches (values 1); `jacobian`
  // has exactly that structure, explicit zeros included, so a sparse factorisation's symbolic
  // analysis can be reused across states.
  using SparseMatrix = Eigen::SparseMatrix<double>;
  SparseMatrix jacobian(const State& x, double t) const;
  const SparseMatrix& jacobian_pattern() const { return pattern_; }
  // JV = J(x) V for the k columns of V (n × k), in O(n k) without forming J.
  void jacobian_product(const State& x, double t, const Eigen::Ref<const Matrix>& v, Eigen::Ref<Matrix> jv) const;
  // The same on transposed blocks, (J V)ᵀ from Vᵀ (k × n), the layout TangentSystem keeps
  // (HasTransposedJacobianProduct): the block products run across the k directions with no
  // transposes per call. vt and jvt must not overlap.
  void transposed_jacobian_product(const State& x, double t, const Eigen::Ref<const Matrix>& vt,
                                   Eigen::Ref<Matrix> jvt) const;

  // (a I − J(x))⁻¹ in J's own structure (full_model_solver.cpp; HasShiftedSolver), for the
  // RODAS stepper's W = I/(γh) − J, O(n) per factorisation. With J = [0 I; K C] the
  // velocities are eliminated: (a² I − a C − K) y_p = b_v + (a − C) b_p, y_v = a y_p − b_p.
  // That matrix is block tridiagonal (3 × 3 blocks along the tether) except for two dense block
  // columns, M's and node 1's (the Encke layout: every relative acceleration subtracts M's,
  // which depends on r_M and ρ_1). The tridiagonal part, nodes 2..n+1, is factorised by block
  // elimination, each pivot block inverted and none exchanged, and the two border columns by a
  // 6 × 6 Schur complement with partial pivoting. A pivot block is a² I plus the tether's
  // stiffness and damping (and with heating the thermal terms below), less the gravity
  // gradient (−2μ/r³ radially): it can only become indefinite for a² below that, steps
  // beyond about 2400 s, or where the elimination meets a near-zero pivot; factorise then
  // returns false (a pivot block's |det| below 1e-10 of the product of its rows' norms, or the
  // Schur complement's reciprocal condition below 1e-12) and RODAS factorises the sparse J
  // with KLU instead. With heating the temperatures are
  // eliminated first: Ṫ_s depends on T_s and on its segment's two nodes only, so
  // y_T = (a − θ)⁻¹ (b_T + Θ y_p) and the position system keeps the structure above, its K
  // gaining H (a − θ)⁻¹ Θ and its right-hand side H (a − θ)⁻¹ b_T (H = ∂A/∂T, Θ = ∂Ṫ/∂X,
  // θ = ∂Ṫ/∂T).
  class ShiftedSolver {
   public:
    bool linearise(const FullModel& model, const State& x, double t);
    bool factorise(double a);
    void solve(State& b) const;  // b ← (a I − J)⁻¹ b

   private:
    using Border = Eigen::Matrix<double, 3, 6>;
    using Mat6 = Eigen::Matrix<double, 6, 6>;
    // The velocity rows' coupling to the eliminated unknowns: J's damping on u, less its
    // thermal columns on the temperatures u_t scaled by 1/(a − θ_s).
    void coupling_product(const double* u, const double* u_t, double* out) const;
    forces::JacobianBlocks linear_;  // J's blocks at the step's start (absolute coordinates)
    forces::BlockKinds kinds_;       // which optional blocks the model fills
    Eigen::ArrayXd inverse_mass_;
    int nodes_ = 0;
    double a_ = 0.0;
    std::vector<double> thermal_scale_;  // heating: 1/(a − θ_s) per segment [s]
    std::vector<forces::Mat3> pivot_inverse_, upper_solved_, lower_solved_;  // P_k⁻¹, P_k⁻¹ U_k, P_k⁻¹ L_k
    std::vector<Border> border_solved_;                               // (T⁻¹ E)_k
    Eigen::PartialPivLU<Mat6> schur_lu_;
    forces::Mat3 upper_1_;  // S(1, 2): row 1 of the border meets node 2
    mutable State work_;
  };

  // The switching functions at x, for event-aware code (HasSwitches): every segment's slack
  // (η − 1) and clamp (P/EA, a switch only where η > 1), and with solar pressure or heating the
  // shadow's edge at every segment centre, and with solar pressure at M and S (forces::Switch). Each changes sign where its force's branch
  // does: across slack the RHS jumps by the damping term EA α_d ℓ̇/ℓ_e (a kink if ℓ̇ = 0), across
  // clamp it is kinked, across a shadow edge it jumps.
  std::vector<forces::Switch> switches(const State& x) const;

  // --- layout ------------------------------------------------------------------------
  int beads() const { return p_.beads; }
  int node_count() const { return p_.beads + 2; }
  int segment_count() const { return p_.beads + 1; }
  static Eigen::Index position_index(int node) { return 3 * node; }
  Eigen::Index velocity_index(int node) const { return 3 * (node_count() + node); }
  Vec3 mother_position(const State& x) const { return x.segment<3>(0); }
  Vec3 mother_velocity(const State& x) const { return x.segment<3>(velocity_index(0)); }
  // The six components of M's state (r_M, v_M): the ones periodic-orbit shooting holds fixed
  // (PeriodicOrbitOptions::held) to find the tether's response to M's orbit.
  std::vector<Eigen::Index> mother_components() const {
    const Eigen::Index v = velocity_index(0);
    return {0, 1, 2, v, v + 1, v + 2};
  }
  // Position and velocity of node i ≥ 1 relative to M.
  Vec3 relative_position(const State& x, int node) const { return x.segment<3>(position_index(node)); }
  Vec3 relative_velocity(const State& x, int node) const { return x.segment<3>(velocity_index(node)); }
  Eigen::Index temperature_index(int segment) const { return 6 * node_count() + segment - 1; }
  double node_mass(int node) const { return mass_[node]; }
  // Natural length at the reference temperature, and at the state's temperature.
  double natural_length(int segment) const { return natural_length_[segment - 1]; }
  double natural_length(const State& x, int segment) const;

  // --- initial state -----------------------------------------------------------------
  // The relative equilibrium on the local vertical at perigee (solved, physics.md §3),
  // rigidly rotated by θ0 about M with an added pitch rate θ̇0. On an elliptic orbit M
  // starts on its Kepler perigee state and the tether is at rest in the orbital frame.
  State initial_state(double pitch0, double pitch_rate0) const;
  double equilibrium_rate() const { return omega_eq_; }          // Ω of the relative equilibrium [rad/s]
  double equilibrium_distance() const { return sub_distance_; }  // |ρ_S| at equilibrium [m]

  // --- observables -------------------------------------------------------------------
  Vec3 sub_in_orbital_frame(const State& x) const;  // ρ_S in o-xyz [m]
  double true_anomaly(const State& x, double t) const;
  double pitch(const State& x, double t) const;
  double pitch_rate(const State& x, double t) const;
  double out_of_plane(const State& x, double t) const;
  double lateral(const State& x, double t) const;       // ρ_x of S [m]
  double longitudinal(const State& x, double t) const;  // |ρ_S| − equilibrium distance [m]
  Eigen::VectorXd tensions(const State& x) const;       // P_j, j = 1..n+1 [N]
  Eigen::VectorXd temperatures(const State& x) const;   // T_j [K] (T_st without heating)
  Eigen::VectorXd densities(const State& x) const;      // ρ_a at each node's altitude [kg/m^3]
  bool mother_in_shadow(const State& x) const;

  // Invariant (no damping, drag, solar pressure or heating; J2 included since its field is
  // static in the inertial frame): kinetic + gravitational + elastic energy, split as
  // orbit + internal so that its change is computed without the cancellation of two
  // 3e13 J numbers: ΔE = Δorbit + Δinternal.
  struct Energy {
    double orbit;     // ½ m_tot |v_M|² − m_tot μ/|r_M| [J]
    double internal;  // the rest: relative kinetic, gravity difference, elastic [J]
  };
  Energy energy(const State& x) const;
  const Parameters& parameters() const { return p_; }
  const Environment& environment() const { return env_; }

 private:
  void measure(const State& x, forces::Geometry& g) const;  // the shared geometry pass
  void linearise(const State& x, forces::JacobianBlocks& b) const;
  void apply(const forces::JacobianBlocks& b, const Eigen::Ref<const Matrix>& v, Eigen::Ref<Matrix> jv) const;
  void apply_to_transposed(const forces::JacobianBlocks& b, const Eigen::Ref<const Matrix>& vt,
                           Eigen::Ref<Matrix> jvt) const;
  template <int K>
  void apply_transposed(const forces::JacobianBlocks& b, const Eigen::Ref<const Eigen::Matrix<double, K, Eigen::Dynamic>>& vt,
                        Eigen::Ref<Eigen::Matrix<double, K, Eigen::Dynamic>> jt) const;
  void solve_equilibrium();
  SparseMatrix build_jacobian_pattern() const;
  void colour_jacobian_columns();

  Parameters p_;
  Environment env_;
  std::vector<double> mass_;               // per node [kg]
  Eigen::ArrayXd inverse_mass_;            // per node [1/kg]
  Eigen::ArrayXd natural_length_;          // per segment, at T_st [m]
  Eigen::ArrayXd inverse_natural_length_;  // per segment [1/m]
  forces::Gravity gravity_;
  forces::Tension tension_;
  forces::Drag drag_;
  forces::Sunlight sunlight_;
  forces::SolarPressure solar_pressure_;
  forces::Heating heating_;
  forces::BlockKinds blocks_;  // the optional Jacobian blocks of the switched-on components
  std::vector<double> eq_depth_;  // per node, depth below M at the relative equilibrium [m]
  double omega_eq_ = 0.0;
  double sub_distance_ = 0.0;
  Vec3 perigee_dir_, normal_dir_, quad_dir_;  // p̂, Ẑ, q̂ = Ẑ × p̂ of the initial orbit
  SparseMatrix pattern_;                      // jacobian_pattern(), built once
  struct Spectrum {
    std::once_flag computed;
    Eigen::VectorXcd values;
  };
  // reference_spectrum(), filled at its first call; copies of the model share it, as they
  // share its parameters.
  std::shared_ptr<Spectrum> reference_spectrum_ = std::make_shared<Spectrum>();
  Eigen::VectorXi colour_;                    // per state component: its column's colour in J's compression
  Matrix seed_;                               // n × colours: seed_(c, colour_[c]) = 1
};

static_assert(System<FullModel> && HasSectionStepLimit<FullModel> && HasStateCheck<FullModel> &&
              HasJacobian<FullModel> && HasJacobianProduct<FullModel> && HasTransposedJacobianProduct<FullModel> &&
              HasSwitches<FullModel> && HasShiftedSolver<FullModel> && HasReferenceSpectrum<FullModel>);

}  // namespace tether
