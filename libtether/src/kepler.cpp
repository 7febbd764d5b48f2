#include "tether/kepler.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "tether/constants.hpp"

namespace tether {

namespace {
constexpr double two_pi = 2.0 * constants::pi;
double wrap_2pi(double angle) {
  const double w = std::fmod(angle, two_pi);
  return w < 0.0 ? w + two_pi : w;
}
}  // namespace

KeplerOrbit KeplerOrbit::from_perigee(double mu, double perigee_radius, double e, double arg_perigee) {
  return KeplerOrbit{mu, perigee_radius * (1.0 + e), e, arg_perigee};
}

double KeplerOrbit::radius(double nu) const { return p / (1.0 + e * std::cos(nu)); }

double KeplerOrbit::nu_dot(double nu) const {
  const double w = 1.0 + e * std::cos(nu);
  return std::sqrt(mu / (p * p * p)) * w * w;
}

double KeplerOrbit::nu_ddot(double nu) const {
  const double w = 1.0 + e * std::cos(nu);
  return -2.0 * (mu / (p * p * p)) * e * std::sin(nu) * w * w * w;
}

double KeplerOrbit::mean_motion() const {
  const double a = p / (1.0 - e * e);
  return std::sqrt(mu / (a * a * a));
}

double KeplerOrbit::quarter_turn_time() const { return 0.5 * constants::pi / nu_dot(0.0); }

double KeplerOrbit::period() const { return two_pi / mean_motion(); }

CartesianState KeplerOrbit::state(double nu) const {
  const double u = omega + nu;
  const double r = radius(nu);
  const double s = std::sqrt(mu / p);
  return {Vec3(r * std::cos(u), r * std::sin(u), 0.0),
          Vec3(-s * (std::sin(u) + e * std::sin(omega)), s * (std::cos(u) + e * std::cos(omega)), 0.0)};
}

double KeplerOrbit::true_anomaly_at(double t, double nu0) const {
  const double E0 = eccentric_from_true(nu0, e);
  const double M0 = E0 - e * std::sin(E0);
  const double M = M0 + mean_motion() * t;
  const double turns = std::floor(M / two_pi);
  const double E = solve_kepler(M - turns * two_pi, e);
  return true_from_eccentric(E, e) + turns * two_pi;
}

double solve_kepler(double mean_anomaly, double e) {
  if (!(e >= 0.0 && e < 1.0)) throw std::invalid_argument("solve_kepler: eccentricity must be in [0, 1)");
  double E = e < 0.8 ? mean_anomaly : constants::pi;
  for (int iter = 0; iter < 100; ++iter) {
    const double f = E - e * std::sin(E) - mean_anomaly;
    const double step = f / (1.0 - e * std::cos(E));
    E -= step;
    if (std::abs(step) <= 4e-16 * std::max(1.0, std::abs(E))) return E;
  }
  return E;  // Newton on this convex function converges; 100 iterations is a hard cap.
}

double true_from_eccentric(double E, double e) {
  return 2.0 * std::atan2(std::sqrt(1.0 + e) * std::sin(E / 2.0), std::sqrt(1.0 - e) * std::cos(E / 2.0));
}

double eccentric_from_true(double nu, double e) {
  return 2.0 * std::atan2(std::sqrt(1.0 - e) * std::sin(nu / 2.0), std::sqrt(1.0 + e) * std::cos(nu / 2.0));
}

OrbitalElements osculating_elements(const Vec3& r, const Vec3& v, double mu) {
  const Vec3 h = r.cross(v);
  const double rn = r.norm();
  const Vec3 ecc = v.cross(h) / mu - r / rn;
  const double e = ecc.norm();
  const double energy = 0.5 * v.squaredNorm() - mu / rn;
  const double a = -mu / (2.0 * energy);
  const double inc = std::atan2(std::hypot(h.x(), h.y()), h.z());
  const Vec3 node = Vec3::UnitZ().cross(h);  // toward the ascending node
  const double nn = node.norm();
  const Vec3 node_dir = nn > 1e-12 * h.norm() ? Vec3(node / nn) : Vec3::UnitX();
  const double raan = wrap_2pi(std::atan2(node_dir.y(), node_dir.x()));
  const Vec3 hhat = h / h.norm();
  const Vec3 q = hhat.cross(node_dir);  // 90° ahead of the node in the orbit plane
  const double u = wrap_2pi(std::atan2(r.dot(q), r.dot(node_dir)));
  double argp = 0.0;
  if (e > 1e-12) argp = wrap_2pi(std::atan2(ecc.dot(q), ecc.dot(node_dir)));
  return {a, e, inc, raan, argp, wrap_2pi(u - argp), u};
}

}  // namespace tether
