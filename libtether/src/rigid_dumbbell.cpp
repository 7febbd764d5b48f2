#include "tether/models/rigid_dumbbell.hpp"

#include <cmath>
#include <stdexcept>

#include "tether/constants.hpp"

namespace tether {

RigidDumbbell::RigidDumbbell(const Parameters& p)
    : p_(p), circular_(p.orbit.e == 0.0), mean_motion_(p.orbit.mean_motion()) {
  if (!(p.length > 0.0)) throw std::invalid_argument("RigidDumbbell: tether length must be positive");
  if (!(p.orbit.e >= 0.0 && p.orbit.e < 1.0)) throw std::invalid_argument("RigidDumbbell: eccentricity must be in [0, 1)");
}

RigidDumbbell RigidDumbbell::from_case(const Case& c) {
  validate(c);
  const double rp = constants::earth_radius + c.orbit.perigee_altitude;
  return RigidDumbbell(Parameters{
      constants::mu_earth,
      KeplerOrbit::from_perigee(constants::mu_earth, rp, c.orbit.eccentricity, c.orbit.arg_perigee),
      c.tether.length,
      0.0,
  });
}

void RigidDumbbell::operator()(const State& x, State& dxdt, double t) const {
  const double nu = anomaly(x, t);
  const double r0 = p_.orbit.radius(nu);
  const double gradient = 3.0 * p_.mu / (r0 * r0 * r0);
  dxdt[0] = x[1];
  dxdt[1] = -p_.orbit.nu_ddot(nu) - gradient * std::sin(x[0]) * std::cos(x[0]);
  if (!circular_) dxdt[2] = p_.orbit.nu_dot(nu);
}

Matrix RigidDumbbell::jacobian(const State& x, double t) const {
  const double nu = anomaly(x, t);
  const double r0 = p_.orbit.radius(nu);
  const double gradient = 3.0 * p_.mu / (r0 * r0 * r0);
  Matrix J = Matrix::Zero(dimension(), dimension());
  J(0, 1) = 1.0;
  J(1, 0) = -gradient * std::cos(2.0 * x[0]);
  if (!circular_) {
    const double e = p_.orbit.e, sn = std::sin(nu), cs = std::cos(nu), w = 1.0 + e * cs;
    const double c2 = p_.mu / std::pow(p_.orbit.p, 3);
    const double dnuddot = -2.0 * c2 * e * (cs * w * w * w - 3.0 * e * sn * sn * w * w);
    const double dgradient = 3.0 * c2 * 3.0 * w * w * (-e * sn);  // d/dν of 3μ w³/p³
    J(1, 2) = -dnuddot - dgradient * std::sin(x[0]) * std::cos(x[0]);
    J(2, 2) = -2.0 * std::sqrt(c2) * w * e * sn;  // dν̇/dν
  }
  return J;
}

double RigidDumbbell::section(const State& x, double t) const { return std::sin(anomaly(x, t)); }

double RigidDumbbell::true_anomaly(const State& x, double t) const { return anomaly(x, t); }

double RigidDumbbell::lateral(const State& x, double) const { return p_.length * std::sin(x[0]); }

double RigidDumbbell::pitch_derivative_in_anomaly(const State& x, double t) const {
  return x[1] / p_.orbit.nu_dot(anomaly(x, t));
}

State RigidDumbbell::initial_state(double pitch0, double pitch_rate0) const {
  State x(dimension());
  x[0] = pitch0;
  x[1] = pitch_rate0;
  if (!circular_) x[2] = p_.nu0;
  return x;
}

double RigidDumbbell::energy(const State& x) const {
  const double s = std::sin(x[0]);
  return 0.5 * x[1] * x[1] + 1.5 * mean_motion_ * mean_motion_ * s * s;
}

}  // namespace tether
