// The steppers' orders of accuracy, measured against the closed-form Kepler orbit, and the
// error measure of their step-size control against Odeint's own.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "tether/constants.hpp"
#include "tether/integrator.hpp"
#include "tether/kepler.hpp"

using namespace tether;

namespace {

// Planar two-body problem, μ = 1: state (x, y, vx, vy).
struct Kepler2D {
  Eigen::Index dimension() const { return 4; }
  void operator()(const State& s, State& ds, double) const {
    const double r3 = std::pow(s[0] * s[0] + s[1] * s[1], 1.5);
    ds << s[2], s[3], -s[0] / r3, -s[1] / r3;
  }
};

// Position error after 0.37 of an e = 0.3 orbit (an end point with no symmetry to hide
// errors), with n fixed steps; the exact answer comes from Kepler's equation.
template <class Stepper>
double fixed_step_error(int n, double& h) {
  const auto orbit = KeplerOrbit::from_perigee(1.0, 1.0, 0.3, 0.0);
  const auto start = orbit.state(0.0);
  State s(4);
  s << start.position.x(), start.position.y(), start.velocity.x(), start.velocity.y();
  const double T = 0.37 * orbit.period();
  h = T / n;
  Stepper stepper;
  odeint::integrate_n_steps(stepper, Kepler2D{}, s, 0.0, h, n);
  const auto end = orbit.state(orbit.true_anomaly_at(T, 0.0));
  return std::hypot(s[0] - end.position.x(), s[1] - end.position.y());
}

// Least-squares slope of log(error) against log(h).
template <class Stepper>
double measured_order(const std::vector<int>& step_counts) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int n : step_counts) {
    double h = 0.0;
    const double y = std::log(fixed_step_error<Stepper>(n, h)), x = std::log(h);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double n = static_cast<double>(step_counts.size());
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

TEST_CASE("Dormand-Prince 5(4) has global order 5", "[integrator][convergence]") {
  // Step counts in the asymptotic range: errors from 1e-8 down to 3e-13, above round-off (1e-15).
  const double order = measured_order<Dopri5>({50, 100, 200, 400});
  INFO("measured order " << order);
  CHECK(std::abs(order - 5.0) < 0.3);
}

TEST_CASE("Runge-Kutta-Fehlberg 7(8) has global order 8", "[integrator][convergence]") {
  // Errors here span 1e-6 to 1e-12; a finer step reaches round-off (1e-15) and flattens the slope.
  const double order = measured_order<Rkf78>({10, 14, 20, 28});
  INFO("measured order " << order);
  CHECK(std::abs(order - 8.0) < 0.3);
}

TEST_CASE("a non-finite state stops the run with the time and the cause", "[integrator]") {
  struct Blowup {
    Eigen::Index dimension() const { return 1; }
    void operator()(const State& s, State& ds, double) const { ds[0] = s[0] * s[0]; }  // x = 1/(1 − t)
  };
  State x(1);
  x << 1.0;
  IntegratorSettings settings;
  try {
    integrate_observed(Blowup{}, x, 0.0, 2.0, 0.1, settings, [](double, const State&) { return true; });
    FAIL("expected an IntegrationError");
  } catch (const IntegrationError& e) {
    INFO(e.what());
    CHECK(e.time() <= 1.0 + 1e-6);
    CHECK(e.time() > 0.9);
  }
}

TEST_CASE("ErrorChecker gives Odeint's default error measure bit for bit", "[integrator]") {
  // Oracle: odeint::default_error_checker, which ErrorChecker replaces to avoid its copies.
  namespace odeint = boost::numeric::odeint;
  const odeint::default_error_checker<double, odeint::vector_space_algebra, odeint::default_operations> reference(
      1e-9, 1e-7);
  const ErrorChecker ours(1e-9, 1e-7);
  odeint::vector_space_algebra algebra;
  std::srand(7);
  for (int trial = 0; trial < 50; ++trial) {
    const State x = State::Random(9) * 1e3, dxdt = State::Random(9), err = State::Random(9) * 1e-6;
    for (const double dt : {0.37, -0.37, 12.5}) {
      State scratch = err;  // Odeint's checker overwrites its error argument
      CHECK(ours.error(algebra, x, dxdt, err, dt) == reference.error(algebra, x, dxdt, scratch, dt));
    }
  }
}
