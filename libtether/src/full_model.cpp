#include "tether/models/full_model.hpp"

#include <cmath>
#include <stdexcept>

#include "tether/constants.hpp"

namespace tether {

namespace {
using Positions = Eigen::Map<const Eigen::Matrix3Xd>;
using MutablePositions = Eigen::Map<Eigen::Matrix3Xd>;

inline Vec3 point_mass_gravity(const Vec3& r, double mu) {
  const double r2 = r.squaredNorm();
  return (-mu / (r2 * std::sqrt(r2))) * r;
}

// −μ (1/|r+ρ| − 1/|r|) without cancellation: μ (2 r·ρ + |ρ|²) / (|r| |r+ρ| (|r| + |r+ρ|)).
inline double potential_difference(const Vec3& r, const Vec3& rho, double mu) {
  const double a = r.norm(), b = (r + rho).norm();
  return mu * (2.0 * r.dot(rho) + rho.squaredNorm()) / (a * b * (a + b));
}
}  // namespace

FullModel::FullModel(const Parameters& p) : p_(p) {
  if (p.beads < 1) throw std::invalid_argument("FullModel: model.nodes must be at least 1");
  if (!(p.mother_mass > 0 && p.sub_mass > 0 && p.linear_density > 0))
    throw std::invalid_argument("FullModel: masses and linear density must be positive");
  if (!(p.length > 0 && p.axial_stiffness > 0 && p.damping >= 0))
    throw std::invalid_argument("FullModel: length and EA must be positive, damping non-negative");
  const int n = p.beads, N = n + 2;
  const double le = p.length / n;
  mass_.assign(N, p.linear_density * le);
  mass_.front() = p.mother_mass;
  mass_.back() = p.sub_mass;
  for (double m : mass_) inverse_mass_.push_back(1.0 / m);
  natural_length_.assign(n + 1, le);
  natural_length_.front() = natural_length_.back() = 0.5 * le;
  perigee_dir_ = Vec3(std::cos(p.orbit.omega), std::sin(p.orbit.omega), 0.0);
  normal_dir_ = Vec3::UnitZ();
  quad_dir_ = normal_dir_.cross(perigee_dir_);
  solve_equilibrium();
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
  });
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
  return x;
}

double FullModel::segment_tension(const Vec3& d, const Vec3& dv, double natural) const {
  const double ell = d.norm();
  const double strain = ell / natural - 1.0;
  if (strain <= 0.0) return 0.0;
  const double P = p_.axial_stiffness * (strain + p_.damping * d.dot(dv) / (ell * natural));
  return P > 0.0 ? P : 0.0;
}

void FullModel::operator()(const State& x, State& dxdt, double) const {
  const int N = node_count();
  const Positions pos(x.data(), 3, N);
  const Positions vel(x.data() + 3 * N, 3, N);
  MutablePositions dpos(dxdt.data(), 3, N);
  MutablePositions acc(dxdt.data() + 3 * N, 3, N);
  dpos = vel;

  // Forces [N], accumulated in acc: tension pulls each end of a taut segment toward the other.
  acc.setZero();
  Vec3 prev_pos = Vec3::Zero(), prev_vel = Vec3::Zero();  // node 0 relative to itself
  for (int j = 1; j < N; ++j) {
    const Vec3 cur_pos = pos.col(j), cur_vel = vel.col(j);
    const Vec3 d = cur_pos - prev_pos;
    const double P = segment_tension(d, cur_vel - prev_vel, natural_length_[j - 1]);
    if (P > 0.0) {
      const Vec3 f = (P / d.norm()) * d;
      acc.col(j - 1) += f;
      acc.col(j) -= f;
    }
    prev_pos = cur_pos;
    prev_vel = cur_vel;
  }

  // Accelerations: M absolute, the others relative to M.
  const Vec3 rM = pos.col(0);
  const Vec3 aM = point_mass_gravity(rM, p_.mu) + inverse_mass_[0] * acc.col(0);
  acc.col(0) = aM;
  for (int i = 1; i < N; ++i) {
    const Vec3 ri = rM + pos.col(i);
    acc.col(i) = point_mass_gravity(ri, p_.mu) + inverse_mass_[i] * acc.col(i) - aM;
  }
}

double FullModel::section(const State& x, double) const {
  const Vec3 r = mother_position(x);
  return r.dot(quad_dir_) / r.norm();
}

std::string FullModel::check_state(const State& x, double) const {
  const Vec3 rM = mother_position(x);
  for (int i = 0; i < node_count(); ++i) {
    const Vec3 r = i == 0 ? rM : Vec3(rM + relative_position(x, i));
    const double h = r.norm() - p_.earth_radius;
    if (h < constants::min_altitude)
      return "node " + std::to_string(i) + " is at altitude " + std::to_string(h / 1e3) +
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
    P[j - 1] = segment_tension(d, dv, natural_length_[j - 1]);
  }
  return P;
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
  internal += vM.dot(momentum_rel);
  for (int j = 1; j <= segment_count(); ++j) {
    const Vec3 d = relative_position(x, j) - (j > 1 ? relative_position(x, j - 1) : Vec3::Zero());
    const double natural = natural_length_[j - 1];
    const double strain = d.norm() / natural - 1.0;
    if (strain > 0.0) internal += 0.5 * p_.axial_stiffness * natural * strain * strain;
  }
  return {0.5 * m_tot * vM.squaredNorm() - m_tot * p_.mu / rM.norm(), internal};
}

}  // namespace tether
