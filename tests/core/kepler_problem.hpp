#pragma once
// The planar Kepler problem (μ = 1) with its closed-form solution: the oracle of the steppers'
// order tests (test_integrator.cpp, test_rosenbrock.cpp).
#include <cmath>

#include "tether/kepler.hpp"
#include "tether/system.hpp"

namespace tether::testing {

// State (x, y, vx, vy), with its Jacobian (for RODAS).
struct Kepler2D {
  Eigen::Index dimension() const { return 4; }
  void operator()(const State& s, State& ds, double) const {
    const double r3 = std::pow(s[0] * s[0] + s[1] * s[1], 1.5);
    ds << s[2], s[3], -s[0] / r3, -s[1] / r3;
  }
  Matrix jacobian(const State& s, double) const {
    const double r2 = s[0] * s[0] + s[1] * s[1], r3 = std::pow(r2, 1.5), r5 = r3 * r2;
    Matrix j = Matrix::Zero(4, 4);
    j(0, 2) = j(1, 3) = 1.0;
    j(2, 0) = 3 * s[0] * s[0] / r5 - 1 / r3;
    j(2, 1) = j(3, 0) = 3 * s[0] * s[1] / r5;
    j(3, 1) = 3 * s[1] * s[1] / r5 - 1 / r3;
    return j;
  }
};

// The e = 0.3 orbit of Kepler2D, perigee at t = 0, and its exact state at time t.
inline KeplerOrbit kepler_orbit() { return KeplerOrbit::from_perigee(1.0, 1.0, 0.3, 0.0); }
inline State kepler_state(double t) {
  const KeplerOrbit orbit = kepler_orbit();
  const auto k = orbit.state(orbit.true_anomaly_at(t, 0.0));
  State s(4);
  s << k.position.x(), k.position.y(), k.velocity.x(), k.velocity.y();
  return s;
}

}  // namespace tether::testing
