#include "tether/models/reduced_model.hpp"

#include <cmath>

#include "tether/constants.hpp"
#include "tether/sin_cos.hpp"

namespace tether {

ReducedModel::ReducedModel(const Parameters& p)
    : p_(p), rates_(p.orbit), circle_(rates_(0.0)), circular_(p.orbit.e == 0.0),
      mean_motion_(std::sqrt(p.mu / (p.orbit.p * p.orbit.p * p.orbit.p))) {
  if (!(p.length > 0.0)) throw std::invalid_argument("ReducedModel: tether length must be positive");
  if (!(p.stiffness > 0.0)) throw std::invalid_argument("ReducedModel: stiffness EA/(l m_S) must be positive");
  if (!(p.orbit.e >= 0.0 && p.orbit.e < 1.0)) throw std::invalid_argument("ReducedModel: eccentricity must be in [0, 1)");
  if (p.mu != p.orbit.mu) throw std::invalid_argument("ReducedModel: mu differs from the orbit's mu");
  // Static stretch on the local vertical at ν0: ÿ(x = 0, y = −s) = 0, solved by Newton from s = l.
  const double r0 = p.orbit.radius(p.nu0), w2 = std::pow(p.orbit.nu_dot(p.nu0), 2), mu = p.mu;
  double s = p.length;
  for (int i = 0; i < 50; ++i) {
    const double f = -mu / ((r0 - s) * (r0 - s)) - w2 * s + mu / (r0 * r0) + p.stiffness * (s - p.length);
    const double df = -2.0 * mu / std::pow(r0 - s, 3) - w2 + p.stiffness;
    const double step = f / df;
    s -= step;
    if (std::abs(step) < 1e-13 * s) break;
  }
  s0_ = s;
}

std::array<const AnomalyRates*, lane_count> ReducedModelLanes::rates_of(const std::array<const ReducedModel*, lane_count>& models) {
  std::array<const AnomalyRates*, lane_count> r{};
  for (int i = 0; i < lane_count; ++i) {
    if (models[i]->dimension() != ReducedModelLanes::dimension)
      throw std::invalid_argument("ReducedModelLanes: a circular orbit's true anomaly is not a state");
    if (models[i]->parameters().spring != models[0]->parameters().spring)
      throw std::invalid_argument("ReducedModelLanes: the four models must have the same spring law");
    r[i] = &models[i]->rates_;
  }
  return r;
}

ReducedModelLanes::ReducedModelLanes(const std::array<const ReducedModel*, lane_count>& models)
    : rates_(rates_of(models)), tension_only_(models[0]->parameters().spring == SpringLaw::tension_only) {
  for (int i = 0; i < lane_count; ++i) {
    mu_[i] = models[i]->parameters().mu;
    stiffness_[i] = models[i]->parameters().stiffness;
    length_[i] = models[i]->parameters().length;
  }
}

ReducedModel ReducedModel::from_case(const Case& c) {
  validate(c);
  const double rp = constants::earth_radius + c.orbit.perigee_altitude;
  return ReducedModel(Parameters{
      constants::mu_earth,
      KeplerOrbit::from_perigee(constants::mu_earth, rp, c.orbit.eccentricity, c.orbit.arg_perigee),
      c.tether.length,
      c.tether.youngs_modulus * c.tether.area / (c.tether.length * c.satellites.sub_mass),
      c.model.spring,
      0.0,
  });
}

ReducedModel::JacobianEntries ReducedModel::jacobian_entries(const State& q, double t) const {
  const Frame f = frame(q, t);
  const double x = q[0], vx = q[1], y = q[2], vy = q[3];
  const double Y = y + f.r0;
  const double D2 = x * x + Y * Y;
  const double D3 = D2 * std::sqrt(D2), D5 = D3 * D2;
  const double mu = p_.mu;
  const double s = std::sqrt(x * x + y * y), s3 = s * s * s;  // not hypot, as in operator()
  const double F = radial_force(s);
  const bool slack = p_.spring == SpringLaw::tension_only && s < p_.length;
  const double G = F / s;
  const double H = slack ? 0.0 : p_.stiffness * p_.length / s3;  // (F' s − F)/s³
  const double w2 = f.nu_dot * f.nu_dot;
  // Gravity gradient of −μ (x, Y)/D³.
  const double gxx = -mu * (1.0 / D3 - 3.0 * x * x / D5), gxy = 3.0 * mu * x * Y / D5;
  const double gyy = -mu * (1.0 / D3 - 3.0 * Y * Y / D5);
  JacobianEntries j{};
  j.j10 = gxx + w2 - (G + H * x * x);
  j.j12 = gxy + f.nu_ddot - H * x * y;
  j.j13 = 2.0 * f.nu_dot;
  j.j30 = gxy - f.nu_ddot - H * x * y;
  j.j32 = gyy + w2 - (G + H * y * y);
  j.j31 = -2.0 * f.nu_dot;
  if (!circular_) {
    // d/dν of r0, ν̇ and ν̈ (kepler.hpp formulas).
    const SinCos trig = sin_cos(f.nu);
    const double e = p_.orbit.e, sn = trig.sin, cs = trig.cos, w = 1.0 + e * cs;
    const double c = mean_motion_;
    const double dr0 = p_.orbit.p * e * sn / (w * w);
    const double dnudot = -2.0 * c * w * e * sn;
    const double dnuddot = -2.0 * c * c * e * (cs * w * w * w - 3.0 * e * sn * sn * w * w);
    j.j14 = gxy * dr0 + 2.0 * f.nu_dot * dnudot * x + dnuddot * y + 2.0 * dnudot * vy;
    j.j34 = gyy * dr0 + 2.0 * f.nu_dot * dnudot * y - dnuddot * x - 2.0 * dnudot * vx -
            2.0 * mu / (f.r0 * f.r0 * f.r0) * dr0;
    j.j44 = dnudot;
  }
  return j;
}

Matrix ReducedModel::jacobian(const State& q, double t) const {
  const JacobianEntries j = jacobian_entries(q, t);
  Matrix J = Matrix::Zero(dimension(), dimension());
  J(0, 1) = 1.0;
  J(2, 3) = 1.0;
  J(1, 0) = j.j10;
  J(1, 2) = j.j12;
  J(1, 3) = j.j13;
  J(3, 0) = j.j30;
  J(3, 1) = j.j31;
  J(3, 2) = j.j32;
  if (!circular_) {
    J(1, 4) = j.j14;
    J(3, 4) = j.j34;
    J(4, 4) = j.j44;
  }
  return J;
}

void ReducedModel::jacobian_product(const State& q, double t, const Eigen::Ref<const Matrix>& v,
                                    Eigen::Ref<Matrix> jv) const {
  const JacobianEntries j = jacobian_entries(q, t);
  for (Eigen::Index c = 0; c < v.cols(); ++c) {
    const double v0 = v(0, c), v1 = v(1, c), v2 = v(2, c), v3 = v(3, c);
    jv(0, c) = v1;
    jv(1, c) = j.j10 * v0 + j.j12 * v2 + j.j13 * v3;
    jv(2, c) = v3;
    jv(3, c) = j.j30 * v0 + j.j31 * v1 + j.j32 * v2;
    if (!circular_) {
      jv(1, c) += j.j14 * v(4, c);
      jv(3, c) += j.j34 * v(4, c);
      jv(4, c) = j.j44 * v(4, c);
    }
  }
}

// sin_cos (sin_cos.hpp), not std::sin: the section is evaluated after every step, and glibc's sin was
// 4% of the reduced sweep's instructions; their values differ by at most 2.3e-16.
double ReducedModel::section(const State& q, double t) const { return sin_cos(true_anomaly(q, t)).sin; }

double ReducedModel::true_anomaly(const State& q, double t) const { return circular_ ? p_.nu0 + circle_.nu_dot * t : q[4]; }

double ReducedModel::pitch(const State& q, double) const { return std::atan2(q[0], -q[2]); }

double ReducedModel::pitch_rate(const State& q, double) const {
  return (q[0] * q[3] - q[2] * q[1]) / (q[0] * q[0] + q[2] * q[2]);
}

double ReducedModel::lateral(const State& q, double) const { return q[0]; }

double ReducedModel::longitudinal(const State& q, double) const { return std::hypot(q[0], q[2]) - s0_; }

double ReducedModel::tension(const State& q, double) const { return radial_force(std::hypot(q[0], q[2])); }

State ReducedModel::initial_state(double pitch0, double pitch_rate0) const {
  State q = State::Zero(dimension());
  q[0] = s0_ * std::sin(pitch0);
  q[2] = -s0_ * std::cos(pitch0);
  q[1] = s0_ * pitch_rate0 * std::cos(pitch0);
  q[3] = s0_ * pitch_rate0 * std::sin(pitch0);
  if (!circular_) q[4] = p_.nu0;
  return q;
}

double ReducedModel::jacobi_constant(const State& q) const {
  const double r0 = p_.orbit.radius(0.0), n2 = circle_.nu_dot * circle_.nu_dot;
  const double x = q[0], y = q[2];
  const double s = std::hypot(x, y);
  const double U = radial_force(s) == 0.0 ? 0.0 : 0.5 * p_.stiffness * (s - p_.length) * (s - p_.length);
  return 0.5 * (q[1] * q[1] + q[3] * q[3]) - p_.mu / std::hypot(x, y + r0) - 0.5 * n2 * (x * x + y * y) -
         p_.mu / (r0 * r0) * y + U;
}

}  // namespace tether
