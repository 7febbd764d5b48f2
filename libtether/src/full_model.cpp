#include "tether/models/full_model.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "tether/case.hpp"
#include "tether/constants.hpp"
#include "tether/environment/gravity.hpp"
#include "tether/environment/solar.hpp"

namespace tether {

namespace {
using Positions = Eigen::Map<const Eigen::Matrix3Xd>;
using MutablePositions = Eigen::Map<Eigen::Matrix3Xd>;

// −μ (1/|r+ρ| − 1/|r|) without cancellation: μ (2 r·ρ + |ρ|²) / (|r| |r+ρ| (|r| + |r+ρ|)).
inline double potential_difference(const Vec3& r, const Vec3& rho, double mu) {
  const double a = r.norm(), b = (r + rho).norm();
  return mu * (2.0 * r.dot(rho) + rho.squaredNorm()) / (a * b * (a + b));
}
}  // namespace

FullModel::Environment FullModel::Environment::from_case(const Case& c) {
  const double delta = c.orbit.inclination_deg * constants::pi / 180.0;
  const double gamma = c.orbit.sun_angle_deg * constants::pi / 180.0;
  Environment e;
  e.j2 = c.environment.j2;
  e.drag = c.environment.drag;
  e.solar_pressure = c.environment.solar_pressure;
  e.heating = c.environment.heating;
  e.j2_coefficient = constants::j2;
  e.spin_axis = Vec3(0.0, std::sin(delta), std::cos(delta));  // physics.md §2
  e.earth_rotation = constants::earth_rotation;
  e.satellite_drag_coefficient = c.satellites.drag_coefficient;
  e.tether_drag_coefficient = c.tether.drag_coefficient;
  e.mother_area = c.satellites.mother_area;
  e.sub_area = c.satellites.sub_area;
  e.mother_sun_area = c.satellites.mother_sun_area;
  e.sub_sun_area = c.satellites.sub_sun_area;
  e.sun_direction = Vec3(std::cos(gamma), std::sin(gamma), 0.0);
  e.solar_pressure_constant = constants::solar_pressure;
  e.satellite_reflectivity = c.satellites.reflectivity;
  e.tether_reflectivity = c.tether.reflectivity;
  e.thermal = {c.tether.solar_absorptivity, c.tether.ir_absorptivity,     c.tether.emissivity,
               c.tether.heat_capacity,      c.tether.expansion_coefficient, c.tether.reference_temperature,
               c.tether.diameter};
  e.solar_flux = constants::solar_flux;
  e.earth_temperature = constants::earth_temperature;
  return e;
}

FullModel::FullModel(const Parameters& p, const Environment& env)
    : p_(p), env_(env), density_(env.atmosphere), heat_(env.thermal, env.solar_flux, env.earth_temperature) {
  if (p.beads < 1) throw std::invalid_argument("FullModel: model.nodes must be at least 1");
  if (!(p.mother_mass > 0 && p.sub_mass > 0 && p.linear_density > 0))
    throw std::invalid_argument("FullModel: masses and linear density must be positive");
  if (!(p.length > 0 && p.axial_stiffness > 0 && p.damping >= 0))
    throw std::invalid_argument("FullModel: length and EA must be positive, damping non-negative");
  // The Sun's frame and the wind assume unit vectors (from_case builds them so).
  for (const auto& [name, v] : {std::pair{"spin_axis", env.spin_axis}, std::pair{"sun_direction", env.sun_direction}})
    if (!(std::abs(v.norm() - 1.0) < 1e-12))
      throw std::invalid_argument(std::string("FullModel: Environment::") + name + " must be a unit vector, its norm is " +
                                  format_number(v.norm()));
  const int n = p.beads, N = n + 2;
  const double le = p.length / n;
  mass_.assign(N, p.linear_density * le);
  mass_.front() = p.mother_mass;
  mass_.back() = p.sub_mass;
  inverse_mass_ = Eigen::Map<const Eigen::ArrayXd>(mass_.data(), N).inverse();
  natural_length_.setConstant(n + 1, le);
  natural_length_[0] = natural_length_[n] = 0.5 * le;
  inverse_natural_length_ = natural_length_.inverse();
  inverse_heat_capacity_ = (env.thermal.heat_capacity * p.linear_density * natural_length_).inverse();
  drag_area_.setConstant(N, env.thermal.diameter * le);
  drag_area_[0] = env.mother_area;
  drag_area_[N - 1] = env.sub_area;
  drag_coefficient_.setConstant(N, env.tether_drag_coefficient);
  drag_coefficient_[0] = drag_coefficient_[N - 1] = env.satellite_drag_coefficient;
  perigee_dir_ = Vec3(std::cos(p.orbit.omega), std::sin(p.orbit.omega), 0.0);
  normal_dir_ = Vec3::UnitZ();
  quad_dir_ = normal_dir_.cross(perigee_dir_);
  sun_across_.col(0) = env.sun_direction.unitOrthogonal();
  sun_across_.col(1) = env.sun_direction.cross(sun_across_.col(0));
  solve_equilibrium();
  pattern_ = build_jacobian_pattern();
  colour_jacobian_columns();
}

FullModel FullModel::from_case(const Case& c) {
  validate(c);
  const double rp = constants::earth_radius + c.orbit.perigee_altitude;
  return FullModel(Parameters{
      c.model.nodes,
      constants::mu_earth,
      constants::earth_radius,
      c.satellites.mother_mass,
      c.satellites.sub_mass,
      c.tether.linear_density,
      c.tether.length,
      c.tether.youngs_modulus * c.tether.area,
      c.tether.damping,
      KeplerOrbit::from_perigee(constants::mu_earth, rp, c.orbit.eccentricity, c.orbit.arg_perigee),
  }, Environment::from_case(c));
}

// Relative equilibrium on the local vertical: every node at radius R_i, at rest in a frame
// rotating at Ω, M at r_p. Marching down from M, node i's balance
//   m_i (Ω² R_i − μ/R_i²) + P_i − P_{i+1} = 0,  P_j = EA (ℓ_j/ℓ_e,j − 1)
// gives each tension from the one above; Ω is the root of the balance left over at S.
void FullModel::solve_equilibrium() {
  const int N = node_count();
  const double r_top = p_.orbit.radius(0.0);
  // Depth below M, summed from the segment lengths so that each offset is exact to its own
  // round-off (radii differences of 6.7e6 m numbers would lose 1e-9 m).
  std::vector<double> depth(N);
  auto residual = [&](double omega) {
    double P = 0.0;  // tension of the segment above the current node
    depth[0] = 0.0;
    for (int i = 0; i < N; ++i) {
      const double R = r_top - depth[i];
      P += mass_[i] * (omega * omega * R - p_.mu / (R * R));
      if (i + 1 < N) depth[i + 1] = depth[i] + natural_length_[i] * (1.0 + P / p_.axial_stiffness);
    }
    return P;  // net force on the chain; zero at equilibrium
  };
  const double n_mid = std::sqrt(p_.mu / std::pow(r_top - 0.5 * p_.length, 3));
  double lo = 0.9 * n_mid, hi = 1.1 * n_mid;
  if (!(residual(lo) < 0.0 && residual(hi) > 0.0))
    throw std::invalid_argument("FullModel: no relative equilibrium on the local vertical was bracketed");
  for (int iter = 0; iter < 200 && hi - lo > 1e-16 * hi; ++iter) {
    const double mid = 0.5 * (lo + hi);
    (residual(mid) < 0.0 ? lo : hi) = mid;
  }
  omega_eq_ = 0.5 * (lo + hi);
  residual(omega_eq_);
  eq_depth_ = depth;
  sub_distance_ = depth.back();
}

State FullModel::initial_state(double pitch0, double pitch_rate0) const {
  const int N = node_count();
  State x = State::Zero(dimension());
  const bool circular = p_.orbit.e == 0.0;
  const Vec3 up = perigee_dir_;  // r̂_M at perigee
  const Vec3 rM = p_.orbit.radius(0.0) * up;
  const Vec3 vM = circular ? Vec3(omega_eq_ * normal_dir_.cross(rM)) : p_.orbit.state(0.0).velocity;
  const double frame_rate = circular ? omega_eq_ : p_.orbit.nu_dot(0.0);
  x.segment<3>(0) = rM;
  x.segment<3>(velocity_index(0)) = vM;
  // Rotation by θ0 about the orbit normal takes (0, −s) to (s sin θ0, −s cos θ0) in o-xyz.
  const Eigen::AngleAxisd rotation(pitch0, normal_dir_);
  for (int i = 1; i < N; ++i) {
    const Vec3 rho = rotation * Vec3(-eq_depth_[i] * up);
    x.segment<3>(position_index(i)) = rho;
    x.segment<3>(velocity_index(i)) = (frame_rate + pitch_rate0) * normal_dir_.cross(rho);
  }
  if (env_.heating) x.tail(segment_count()).setConstant(env_.thermal.T_st);
  return x;
}

// P = EA [(η − 1) + α_d ℓ̇/ℓ_e] with ℓ̇ = (d · ḋ)/ℓ; zero when slack or when it would push.
// Takes 1/ℓ and 1/ℓ_e: the RHS needs 1/ℓ for the force direction anyway, and divisions are
// the costliest operations of the segment loop. A zero-length segment is slack: its strain is
// −1, or NaN when the RHS derives 1/ℓ_e as ℓ/(ℓ ℓ_e) = 0·∞, hence the negated test.
double FullModel::segment_tension(double ell, double inv_ell, double d_dot_dv, double inv_natural) const {
  const double strain = ell * inv_natural - 1.0;
  if (!(strain > 0.0)) return 0.0;
  const double P = p_.axial_stiffness * (strain + p_.damping * d_dot_dv * inv_ell * inv_natural);
  return P > 0.0 ? P : 0.0;
}

double FullModel::natural_length(const State& x, int segment) const {
  const double l0 = natural_length_[segment - 1];
  if (!env_.heating) return l0;
  return environment::natural_length(l0, env_.thermal.alpha_l, x[temperature_index(segment)], env_.thermal.T_st);
}

namespace {
// One RHS evaluation's scratch, per thread (thread_local below, so that one model may be
// shared by threads). The RHS runs in passes over these contiguous arrays so that the square
// roots, divisions and per-node factors, most of its cycles, vectorise across nodes and
// segments. Index k: node k (0 = M), or segment k + 1 (joining nodes k and k + 1). Pass 1
// leaves squares in ell, speed and projected, and |r_c|² in view; pass 2 replaces them.
struct RhsScratch {
  Eigen::Matrix3Xd r, wind;                  // per node: inertial position [m], velocity in the air [m/s]
  Eigen::Matrix3Xd d, dv, pull;              // per segment: lower − upper node [m], its rate [m/s],
                                             //   tension force on the upper node [N]
  Eigen::ArrayXd r2, inv_r, speed, density;  // per node: |r|², 1/|r|, |v_r|, ρ_a
  Eigen::ArrayXd radial, axial, drag, srp;   // per node: gravity_coefficients [1/s², m/s²],
                                             //   drag_factor [kg/s], SRP force along e_sun [N]
  Eigen::ArrayXd ell, inv_ell, d_dot_dv;     // per segment: ℓ, 1/ℓ, d·ḋ
  Eigen::ArrayXd natural, inv_natural;       // per segment: ℓ_e(T), 1/ℓ_e(T)
  Eigen::ArrayXd projected, view;            // per segment: ℓ|sin β| (0 in shadow), f
  Eigen::ArrayXd element_srp;                // per segment: SRP force along e_sun [N]

  void resize(int nodes) {
    const int segments = nodes - 1;
    for (Eigen::Matrix3Xd* m : {&r, &wind}) m->resize(3, nodes);
    for (Eigen::Matrix3Xd* m : {&d, &dv, &pull}) m->resize(3, segments);
    for (Eigen::ArrayXd* a : {&r2, &inv_r, &speed, &density, &radial, &axial, &drag, &srp}) a->resize(nodes);
    for (Eigen::ArrayXd* a : {&ell, &inv_ell, &d_dot_dv, &natural, &inv_natural, &projected, &view, &element_srp})
      a->resize(segments);
  }
};
}  // namespace

// Most loops over 3-vectors read the flat arrays through raw pointers, so that the compiler
// vectorises them across nodes (stride-3 loads); -fno-trapping-math lets it turn the shadow
// test into a select.
void FullModel::operator()(const State& x, State& dxdt, double) const {
  const int N = node_count(), S = N - 1;
  const Positions pos(x.data(), 3, N);
  const Positions vel(x.data() + 3 * N, 3, N);
  MutablePositions dpos(dxdt.data(), 3, N);
  MutablePositions acc(dxdt.data() + 3 * N, 3, N);
  dpos = vel;
  const Vec3 rM = pos.col(0), vM = vel.col(0);
  const Vec3 sun = env_.sun_direction, k_axis = env_.spin_axis;
  const double re = p_.earth_radius;
  const bool segment_sunlight = env_.solar_pressure || env_.heating;
  thread_local RhsScratch w;
  if (w.r.cols() != N) w.resize(N);

  // Pass 1, geometry up to squared norms. Node 0's relative position is zero, not rM.
  w.r = pos.colwise() + rM;
  w.r.col(0) = rM;
  w.d = pos.rightCols(S) - pos.leftCols(S);
  w.d.col(0) = pos.col(1);
  w.dv = vel.rightCols(S) - vel.leftCols(S);
  w.dv.col(0) = vel.col(1);
  w.r2 = w.r.colwise().squaredNorm().transpose();
  w.ell = w.d.colwise().squaredNorm().transpose();
  w.d_dot_dv = w.d.cwiseProduct(w.dv).colwise().sum().transpose();
  const double* r = w.r.data();
  if (segment_sunlight) {
    // Segment centres in the Sun's frame (e_sun, u1, u2): the distance along the light and the
    // square across it give the shadow test and |r_c|²; the segment's squares across it give
    // (ℓ|sin β|)² = |d × e_sun|² (solar.hpp: sunlit_projected_length).
    const Vec3 u1 = sun_across_.col(0), u2 = sun_across_.col(1);
    const double* d = w.d.data();
    double *projected = w.projected.data(), *centre2 = w.view.data();
    for (int k = 0; k < S; ++k) {
      const double* ends = r + 3 * k;  // node k, then node k + 1
      const double* dk = d + 3 * k;
      const double cx = 0.5 * (ends[0] + ends[3]), cy = 0.5 * (ends[1] + ends[4]), cz = 0.5 * (ends[2] + ends[5]);
      const double along = cx * sun[0] + cy * sun[1] + cz * sun[2];
      const double c1 = cx * u1[0] + cy * u1[1] + cz * u1[2], c2 = cx * u2[0] + cy * u2[1] + cz * u2[2];
      const double across2 = c1 * c1 + c2 * c2;
      const double q1 = dk[0] * u1[0] + dk[1] * u1[1] + dk[2] * u1[2];
      const double q2 = dk[0] * u2[0] + dk[1] * u2[1] + dk[2] * u2[2];
      projected[k] = environment::in_cylindrical_shadow(along, across2, re) ? 0.0 : q1 * q1 + q2 * q2;
      centre2[k] = along * along + across2;
    }
  }
  if (env_.drag) {
    w.wind = vel.colwise() + vM;
    w.wind.col(0) = vM;
    for (int i = 0; i < N; ++i) {
      Eigen::Map<Vec3> vi(w.wind.data() + 3 * i);
      vi = environment::co_rotating_wind_velocity(Eigen::Map<const Vec3>(r + 3 * i), vi, env_.earth_rotation, k_axis);
    }
    w.speed = w.wind.colwise().squaredNorm().transpose();
  }

  // Pass 2, the square roots and divisions.
  w.ell = w.ell.sqrt();
  w.inv_r = w.r2.sqrt().inverse();
  const Eigen::Map<const Eigen::ArrayXd> temperature(x.data() + temperature_index(1), env_.heating ? S : 0);
  if (env_.heating) {
    // ℓ_e(T), then one division for two: q = 1/(ℓ ℓ_e) gives 1/ℓ = ℓ_e q and 1/ℓ_e = ℓ q.
    for (int k = 0; k < S; ++k)
      w.natural[k] = environment::natural_length(natural_length_[k], env_.thermal.alpha_l, temperature[k],
                                                 env_.thermal.T_st);
    w.inv_ell = (w.ell * w.natural).inverse();
    w.inv_natural = w.ell * w.inv_ell;
    w.inv_ell *= w.natural;
    for (int k = 0; k < S; ++k) w.view[k] = environment::view_factor_of_squared_distance(w.view[k], re);
  } else {
    w.inv_ell = w.ell.inverse();
  }
  if (segment_sunlight) w.projected = w.projected.sqrt();
  if (env_.drag) {
    w.speed = w.speed.sqrt();
    const environment::DensityProfile density = density_;  // a local: provably not aliased by the stores
    for (int i = 0; i < N; ++i) w.density[i] = density(w.r2[i] * w.inv_r[i] - re);
  }
  const Eigen::ArrayXd& inv_natural = env_.heating ? w.inv_natural : inverse_natural_length_;

  // Pass 3, per-segment and per-node factors.
  for (int k = 0; k < S; ++k) {  // tension pulls each end of a taut segment toward the other
    const double P = segment_tension(w.ell[k], w.inv_ell[k], w.d_dot_dv[k], inv_natural[k]);
    const double pull = P > 0.0 ? P * w.inv_ell[k] : 0.0;  // P/ℓ; 0, not 0·∞, for a zero-length segment
    for (int c = 0; c < 3; ++c) w.pull(c, k) = pull * w.d(c, k);
  }
  for (int i = 0; i < N; ++i) {
    const double* ri = r + 3 * i;
    const double z = ri[0] * k_axis[0] + ri[1] * k_axis[1] + ri[2] * k_axis[2];
    const environment::GravityCoefficients g =
        environment::gravity_coefficients(w.inv_r[i], z, p_.mu, re, env_.j2_coefficient, env_.j2);
    w.radial[i] = g.radial;
    w.axial[i] = g.axial;
  }
  if (env_.drag) {
    for (int i = 0; i < N; ++i)
      w.drag[i] = environment::drag_factor(w.speed[i], w.density[i], drag_coefficient_[i], drag_area_[i]);
  }
  if (env_.solar_pressure) {
    // A lit segment's force, on the area d ℓ|sin β| (0 in shadow), goes half to each end node;
    // a lit satellite adds its plate.
    for (int k = 0; k < S; ++k)
      w.element_srp[k] = environment::solar_pressure_factor(env_.solar_pressure_constant, env_.tether_reflectivity,
                                                            env_.thermal.diameter * w.projected[k]);
    w.srp.head(S) = 0.5 * w.element_srp;
    w.srp[S] = 0.0;
    w.srp.tail(S) += 0.5 * w.element_srp;
    if (!environment::in_shadow(rM, sun, re))
      w.srp[0] += environment::solar_pressure_factor(env_.solar_pressure_constant, env_.satellite_reflectivity,
                                                     env_.mother_sun_area);
    if (!environment::in_shadow(w.r.col(S), sun, re))
      w.srp[S] += environment::solar_pressure_factor(env_.solar_pressure_constant, env_.satellite_reflectivity,
                                                     env_.sub_sun_area);
  }
  if (env_.heating) {
    Eigen::Map<Eigen::ArrayXd> rate(dxdt.data() + temperature_index(1), S);
    for (int k = 0; k < S; ++k) {
      const double phi_s = heat_.solar * w.projected[k];  // φ_s = α_sr I_s d ℓ|sin β|, zero in shadow
      const double phi_e = environment::earth_ir_power(heat_.earth_ir, w.ell[k], w.view[k]);
      const double phi_t = environment::emitted_power(heat_.emission, temperature[k], w.ell[k]);
      rate[k] = (phi_s + phi_e - phi_t) * inverse_heat_capacity_[k];
    }
  }

  // Pass 4, accelerations: a_i = radial r_i + axial k + (tension + drag v_r + SRP e_sun)/m_i.
  // M's acceleration is absolute, the others' relative to M.
  acc.leftCols(S) = w.pull;
  acc.col(S).setZero();
  acc.rightCols(S) -= w.pull;
  double* const a = acc.data();
  for (int i = 0; i < N; ++i)  // (axial = 0 without J2)
    for (int c = 0; c < 3; ++c)
      a[3 * i + c] = w.radial[i] * r[3 * i + c] + w.axial[i] * k_axis[c] + inverse_mass_[i] * a[3 * i + c];
  if (env_.drag) {
    const double* const v = w.wind.data();
    for (int i = 0; i < N; ++i)
      for (int c = 0; c < 3; ++c) a[3 * i + c] += inverse_mass_[i] * w.drag[i] * v[3 * i + c];
  }
  if (env_.solar_pressure) {
    for (int i = 0; i < N; ++i)
      for (int c = 0; c < 3; ++c) a[3 * i + c] += inverse_mass_[i] * w.srp[i] * sun[c];
  }
  const Vec3 aM = acc.col(0);
  acc.rightCols(S).colwise() -= aM;
}

double FullModel::section(const State& x, double) const {
  const Vec3 r = mother_position(x);
  return r.dot(quad_dir_) / r.norm();
}

std::string FullModel::check_state(const State& x, double) const {
  // Called after every step: compares squared radii, so that no square root is taken
  // unless a node is below the floor. (Non-finite states are the caller's: it tests them first.)
  const Vec3 rM = mother_position(x);
  const double min_radius = p_.earth_radius + constants::min_altitude;
  for (int i = 0; i < node_count(); ++i) {
    const Vec3 r = i == 0 ? rM : Vec3(rM + relative_position(x, i));
    if (r.squaredNorm() >= min_radius * min_radius) continue;
    return "node " + std::to_string(i) + " is at altitude " + std::to_string((r.norm() - p_.earth_radius) / 1e3) +
           " km, below the 100 km floor of the atmosphere and gravity models (re-entry)";
  }
  return {};
}

Vec3 FullModel::sub_in_orbital_frame(const State& x) const {
  const Vec3 r = mother_position(x), v = mother_velocity(x);
  const Vec3 y = r.normalized();
  const Vec3 z = r.cross(v).normalized();
  const Vec3 xo = y.cross(z);
  const Vec3 rho = relative_position(x, node_count() - 1);
  return {rho.dot(xo), rho.dot(y), rho.dot(z)};
}

double FullModel::true_anomaly(const State& x, double) const {
  // Argument of latitude from the initial perigee, u − ω. It equals M's true anomaly on a
  // Kepler orbit, and unlike M's osculating ν it stays defined on a circular orbit, where
  // the tether's pull gives M a spurious osculating eccentricity of a few 1e-6.
  const Vec3 r = mother_position(x);
  const double a = std::atan2(r.dot(quad_dir_), r.dot(perigee_dir_));
  return a < 0.0 ? a + 2.0 * constants::pi : a;
}

double FullModel::pitch(const State& x, double) const {
  const Vec3 rho = sub_in_orbital_frame(x);
  return std::atan2(rho.x(), -rho.y());
}

double FullModel::pitch_rate(const State& x, double) const {
  // In-frame velocity: ρ̇_o = R (ρ̇ − ω_f × ρ), with the frame rate ω_f = (r × v)/r².
  const Vec3 r = mother_position(x), v = mother_velocity(x);
  const Vec3 y = r.normalized();
  const Vec3 h = r.cross(v);
  const Vec3 z = h.normalized();
  const Vec3 xo = y.cross(z);
  const Vec3 omega_f = h / r.squaredNorm();
  const int S = node_count() - 1;
  const Vec3 rho = relative_position(x, S);
  const Vec3 rel = relative_velocity(x, S) - omega_f.cross(rho);
  const double px = rho.dot(xo), py = rho.dot(y), vx = rel.dot(xo), vy = rel.dot(y);
  return (px * vy - py * vx) / (px * px + py * py);
}

double FullModel::out_of_plane(const State& x, double) const {
  const Vec3 rho = sub_in_orbital_frame(x);
  return std::asin(rho.z() / rho.norm());
}

double FullModel::lateral(const State& x, double) const { return sub_in_orbital_frame(x).x(); }

double FullModel::longitudinal(const State& x, double) const {
  return relative_position(x, node_count() - 1).norm() - sub_distance_;
}

Eigen::VectorXd FullModel::tensions(const State& x) const {
  Eigen::VectorXd P(segment_count());
  for (int j = 1; j <= segment_count(); ++j) {
    const Vec3 d = relative_position(x, j) - (j > 1 ? relative_position(x, j - 1) : Vec3::Zero());
    const Vec3 dv = relative_velocity(x, j) - (j > 1 ? relative_velocity(x, j - 1) : Vec3::Zero());
    P[j - 1] = segment_tension(d.norm(), 1.0 / d.norm(), d.dot(dv), 1.0 / natural_length(x, j));
  }
  return P;
}

Eigen::VectorXd FullModel::temperatures(const State& x) const {
  if (env_.heating) return x.tail(segment_count());
  return Eigen::VectorXd::Constant(segment_count(), env_.thermal.T_st);
}

Eigen::VectorXd FullModel::densities(const State& x) const {
  Eigen::VectorXd rho(node_count());
  const Vec3 rM = mother_position(x);
  for (int i = 0; i < node_count(); ++i) {
    const Vec3 r = i ? Vec3(rM + relative_position(x, i)) : rM;
    rho[i] = env_.atmosphere.density(r.norm() - p_.earth_radius);
  }
  return rho;
}

bool FullModel::mother_in_shadow(const State& x) const {
  return environment::in_shadow(mother_position(x), env_.sun_direction, p_.earth_radius);
}

FullModel::Energy FullModel::energy(const State& x) const {
  const int N = node_count();
  const Vec3 rM = mother_position(x), vM = mother_velocity(x);
  double m_tot = 0.0, internal = 0.0;
  Vec3 momentum_rel = Vec3::Zero();
  for (int i = 0; i < N; ++i) {
    m_tot += mass_[i];
    if (i == 0) continue;
    const Vec3 rho = relative_position(x, i), rho_dot = relative_velocity(x, i);
    momentum_rel += mass_[i] * rho_dot;
    internal += 0.5 * mass_[i] * rho_dot.squaredNorm() + mass_[i] * potential_difference(rM, rho, p_.mu);
  }
  if (env_.j2) {
    for (int i = 0; i < N; ++i) {
      const Vec3 r = i ? Vec3(rM + relative_position(x, i)) : rM;
      internal += mass_[i] * environment::j2_potential(r, p_.mu, p_.earth_radius, env_.j2_coefficient, env_.spin_axis);
    }
  }
  internal += vM.dot(momentum_rel);
  for (int j = 1; j <= segment_count(); ++j) {
    const Vec3 d = relative_position(x, j) - (j > 1 ? relative_position(x, j - 1) : Vec3::Zero());
    const double natural = natural_length(x, j);
    const double strain = d.norm() / natural - 1.0;
    if (strain > 0.0) internal += 0.5 * p_.axial_stiffness * natural * strain * strain;
  }
  return {0.5 * m_tot * vM.squaredNorm() - m_tot * p_.mu / rM.norm(), internal};
}

}  // namespace tether
