#include "tether/models/full_model.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "tether/case.hpp"
#include "tether/constants.hpp"
#include "tether/environment/solar.hpp"

namespace tether {

namespace {
using forces::MutableNodeVectors;
using forces::NodeVectors;

const FullModel::Parameters& checked(const FullModel::Parameters& p, const FullModel::Environment& env) {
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
  return p;
}

// Per node: M, n beads of ρ l/n, S [kg].
std::vector<double> node_masses(const FullModel::Parameters& p) {
  std::vector<double> m(static_cast<std::size_t>(p.beads) + 2, p.linear_density * (p.length / p.beads));
  m.front() = p.mother_mass;
  m.back() = p.sub_mass;
  return m;
}

// Per segment: l_e/2, l_e, ..., l_e, l_e/2 at T_st [m].
Eigen::ArrayXd reference_lengths(const FullModel::Parameters& p) {
  Eigen::ArrayXd l = Eigen::ArrayXd::Constant(p.beads + 1, p.length / p.beads);
  l[0] = l[p.beads] = 0.5 * p.length / p.beads;
  return l;
}

// Per node, one value for the satellites' ends and another for the beads.
Eigen::ArrayXd per_node(int beads, double satellite_mother, double bead, double satellite_sub) {
  Eigen::ArrayXd a = Eigen::ArrayXd::Constant(beads + 2, bead);
  a[0] = satellite_mother;
  a[beads + 1] = satellite_sub;
  return a;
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
    : p_(checked(p, env)), env_(env), mass_(node_masses(p)),
      inverse_mass_(Eigen::Map<const Eigen::ArrayXd>(mass_.data(), p.beads + 2).inverse()),
      natural_length_(reference_lengths(p)), inverse_natural_length_(natural_length_.inverse()),
      gravity_(p.mu, p.earth_radius, env.j2, env.j2_coefficient, env.spin_axis),
      tension_(p.axial_stiffness, p.damping),
      drag_(env.atmosphere, p.earth_radius, env.earth_rotation, env.spin_axis,
            per_node(p.beads, env.mother_area, env.thermal.diameter * (p.length / p.beads), env.sub_area),
            per_node(p.beads, env.satellite_drag_coefficient, env.tether_drag_coefficient, env.satellite_drag_coefficient)),
      sunlight_(env.sun_direction, p.earth_radius),
      solar_pressure_(env.sun_direction, p.earth_radius, env.solar_pressure_constant, env.satellite_reflectivity,
                      env.tether_reflectivity, env.thermal.diameter, env.mother_sun_area, env.sub_sun_area),
      heating_(env.thermal, env.solar_flux, env.earth_temperature, env.sun_direction, p.earth_radius,
               natural_length_, p.linear_density) {
  perigee_dir_ = Vec3(std::cos(p.orbit.omega), std::sin(p.orbit.omega), 0.0);
  normal_dir_ = Vec3::UnitZ();
  quad_dir_ = normal_dir_.cross(perigee_dir_);
  if (env.drag) blocks_ = blocks_ | forces::Drag::blocks;
  if (env.solar_pressure) blocks_ = blocks_ | forces::SolarPressure::blocks;
  if (env.heating) blocks_ = blocks_ | forces::Heating::blocks;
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

double FullModel::natural_length(const State& x, int segment) const {
  const double l0 = natural_length_[segment - 1];
  if (!env_.heating) return l0;
  return environment::natural_length(l0, env_.thermal.alpha_l, x[temperature_index(segment)], env_.thermal.T_st);
}

// Positions, segment vectors and their rates, then the square roots and divisions, each pass
// over contiguous arrays so that it vectorises. Node 0's relative position is zero, not r_M.
void FullModel::measure(const State& x, forces::Geometry& g) const {
  const int N = node_count(), S = N - 1;
  if (g.nodes != N) g.resize(N);
  const NodeVectors pos(x.data(), 3, N), vel(x.data() + 3 * N, 3, N);
  const Vec3 rM = pos.col(0);
  g.mother_velocity = vel.col(0);
  g.velocity = vel.data();
  g.temperature = env_.heating ? x.data() + temperature_index(1) : nullptr;
  g.r = pos.colwise() + rM;
  g.r.col(0) = rM;
  g.d = pos.rightCols(S) - pos.leftCols(S);
  g.d.col(0) = pos.col(1);
  g.dv = vel.rightCols(S) - vel.leftCols(S);
  g.dv.col(0) = vel.col(1);
  g.r2 = g.r.colwise().squaredNorm().transpose();
  g.ell = g.d.colwise().squaredNorm().transpose();
  g.ell = g.ell.sqrt();  // apart from the norms' pass: Eigen vectorises it only as an array of its own
  g.d_dot_dv = g.d.cwiseProduct(g.dv).colwise().sum().transpose();
  g.inv_r = g.r2.sqrt().inverse();
  if (env_.heating) {
    heating_.expand(g);
  } else {
    g.inv_ell = g.ell.inverse();
    g.inv_natural = inverse_natural_length_.data();
  }
  if (env_.solar_pressure || env_.heating) sunlight_.measure(g);
}

// a_i = g_i + F_i/m_i, F the sum of the switched-on components' forces. M's acceleration is
// absolute, the others' relative to M.
void FullModel::operator()(const State& x, State& dxdt, double) const {
  const int N = node_count();
  thread_local struct {
    forces::Geometry geometry;
    forces::Scratch scratch;
  } w;
  forces::Geometry& g = w.geometry;
  forces::Scratch& s = w.scratch;
  if (g.nodes != N) s.resize(N);
  measure(x, g);
  MutableNodeVectors(dxdt.data(), 3, N) = NodeVectors(x.data() + 3 * N, 3, N);
  MutableNodeVectors acc(dxdt.data() + 3 * N, 3, N);  // the forces, until the assembly
  tension_.set_forces(g, s, acc);
  if (env_.drag) drag_.add_forces(g, s, acc);
  if (env_.solar_pressure) solar_pressure_.add_forces(g, s, acc);
  if (env_.heating) heating_.rates(g, dxdt.data() + temperature_index(1));
  gravity_.field(g, s);
  const Vec3 k_axis = gravity_.spin_axis();
  const double* const r = g.r.data();
  double* const a = acc.data();
  const auto absolute = [&](int i, int c) {  // (axial = 0 without J2)
    return s.radial[i] * r[3 * i + c] + s.axial[i] * k_axis[c] + inverse_mass_[i] * a[3 * i + c];
  };
  for (int c = 0; c < 3; ++c) a[c] = absolute(0, c);
  const Vec3 aM = acc.col(0);
  for (int i = 1; i < N; ++i)
    for (int c = 0; c < 3; ++c) a[3 * i + c] = absolute(i, c) - aM[c];
}

// Per-thread geometry, as tensions(): the tangent flow calls this after every step.
std::vector<forces::Switch> FullModel::switches(const State& x) const {
  thread_local forces::Geometry g;
  measure(x, g);
  std::vector<forces::Switch> out;
  out.reserve(3 * segment_count() + 2);
  tension_.switches(g, out);
  if (env_.solar_pressure || env_.heating) sunlight_.switches(g, out);
  if (env_.solar_pressure) solar_pressure_.switches(g, out);
  return out;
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

// From the RHS's own geometry, so that a segment is slack here exactly when it is in the RHS
// (the map's slack observer calls this after every step: its scratch is per thread).
Eigen::VectorXd FullModel::tensions(const State& x) const {
  thread_local forces::Geometry g;
  measure(x, g);
  Eigen::VectorXd P(segment_count());
  for (int k = 0; k < segment_count(); ++k) P[k] = tension_.tension(g.ell[k], g.inv_ell[k], g.d_dot_dv[k], g.inv_natural[k]);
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
  const Vec3 vM = mother_velocity(x);
  double m_tot = 0.0, kinetic = 0.0;
  Vec3 momentum_rel = Vec3::Zero();
  for (int i = 0; i < N; ++i) {
    m_tot += mass_[i];
    if (i == 0) continue;
    const Vec3 rho_dot = relative_velocity(x, i);
    momentum_rel += mass_[i] * rho_dot;
    kinetic += 0.5 * mass_[i] * rho_dot.squaredNorm();
  }
  forces::Geometry g;
  measure(x, g);
  const forces::Gravity::Potential potential = gravity_.energy(NodeVectors(x.data(), 3, N), mass_);
  return {0.5 * m_tot * vM.squaredNorm() + potential.orbit,
          kinetic + vM.dot(momentum_rel) + potential.internal + tension_.energy(g)};
}

}  // namespace tether
