#pragma once
// The planar Kepler problem (μ = 1) with its closed-form solution: the oracle of the steppers'
// order tests (test_integrator.cpp, test_lsrk134.cpp, test_rosenbrock.cpp), and those tests'
// measuring tools.
#include <catch2/catch.hpp>
#include <cmath>
#include <utility>
#include <vector>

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

// Least-squares slope of log(y) against log(x): a measured order from (h, error) points.
inline double log_log_slope(const std::vector<std::pair<double, double>>& points) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [px, py] : points) {
    const double x = std::log(px), y = std::log(py);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double n = static_cast<double>(points.size());
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// The global order of a stepper held at a fixed step (make(h) builds it) on 0.37 of the orbit
// (an end point with no symmetry to hide errors) in n steps for each n: the slope of the log of
// the position error against log h.
template <class Make>
double fixed_step_order(Make make, const std::vector<int>& step_counts) {
  const double T = 0.37 * kepler_orbit().period();
  std::vector<std::pair<double, double>> points;
  for (const int n : step_counts) {
    auto stepper = make(T / n);
    stepper.initialize(kepler_state(0.0), 0.0, T / n);
    for (int k = 0; k < n; ++k) stepper.do_step(Kepler2D{});
    REQUIRE(stepper.current_time() == Approx(T).epsilon(1e-14));
    const State end = kepler_state(stepper.current_time());
    const double error = std::hypot(stepper.current_state()[0] - end[0], stepper.current_state()[1] - end[1]);
    INFO(n << " steps: error " << error);
    points.emplace_back(T / n, error);
  }
  return log_log_slope(points);
}

// The order of a dense output at θ: one fixed step h from perigee for each h (make(h) builds
// the stepper), read at θh inside it, where an order-p interpolant is off by O(h^(p+1)) while
// the step's end point is off by a higher power, so the interpolant's error shows alone. It
// must meet the step's ends: y_n exactly, y_{n+1} to round-off (checked here).
template <class Make>
double dense_output_order(Make make, const std::vector<double>& steps, double theta) {
  std::vector<std::pair<double, double>> points;
  for (const double h : steps) {
    auto stepper = make(h);
    stepper.initialize(kepler_state(0.0), 0.0, h);
    stepper.do_step(Kepler2D{});
    REQUIRE(stepper.current_time() == h);
    State x(4);
    stepper.calc_state(theta * h, x);
    const State exact = kepler_state(theta * h);
    const double error = std::hypot(x[0] - exact[0], x[1] - exact[1]);
    INFO("h = " << h << ": error " << error);
    points.emplace_back(h, error);
    stepper.calc_state(h, x);
    CHECK((x - stepper.current_state()).norm() < 1e-15);
    stepper.calc_state(0.0, x);
    CHECK(x == stepper.previous_state());
  }
  return log_log_slope(points) - 1.0;
}

// A step adjuster that keeps the step fixed and records each accepted step's error estimate,
// so that a test reads the estimate's power of h.
struct RecordingAdjuster {
  double* error;
  double decrease_step(double dt, double, int) { return dt; }
  double increase_step(double dt, double e, int) {
    *error = e;
    return dt;
  }
  bool check_step_size_limit(double) { return true; }
  double get_max_dt() const { return 0.0; }
};

}  // namespace tether::testing
