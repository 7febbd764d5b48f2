// Niegemann-Diehl-Busch LSRK(13,4) (lsrk134.hpp): its tableau against the order conditions, its
// orders (solution, dense output, error estimate) on the closed-form Kepler orbit, its cost per
// step, and its step on the full model, where the stability of the axial modes sets it.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "tether/integrator.hpp"
#include "tether/models/full_model.hpp"
#include "tether/settings.hpp"

#include "kepler_problem.hpp"

using namespace tether;

namespace {

using testing::Kepler2D;
using testing::kepler_orbit;
State kepler_start() { return testing::kepler_state(0.0); }
double position_error(const State& x, double t) {
  const State exact = testing::kepler_state(t);
  return std::hypot(x[0] - exact[0], x[1] - exact[1]);
}

// Held at the fixed step h: tolerances so loose that every step is accepted, and a step limit
// of h that the controller's growth reaches from the first step on.
DenseLsrk134 fixed_step_lsrk134(double h) { return DenseLsrk134(ErrorChecker(1e10, 0.0), PiStepAdjuster(h)); }

// Least-squares slope of log(y) against log(x).
double log_log_slope(const std::vector<std::pair<double, double>>& points) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [px, py] : points) {
    sx += std::log(px);
    sy += std::log(py);
    sxx += std::log(px) * std::log(px);
    sxy += std::log(px) * std::log(py);
  }
  const double n = static_cast<double>(points.size());
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

TEST_CASE("LSRK(13,4)'s tableau has order 4 and its error estimate order 3", "[integrator][lsrk134]") {
  // Oracle: Butcher's order conditions (Hairer, Nørsett & Wanner I, §II.2), on the tableau the
  // 2N coefficients define. The published 16 digits meet those of order 4 to a few 1e-16; an
  // order-5 condition fails, so the order is exactly 4. The estimate's weights b − d meet those
  // of order 3 (d·1, d·c, d·c², d·Ac = 0), with d·A²c = 1/2000 (lsrk134.hpp).
  const Lsrk134Tableau& t = Lsrk134Tableau::get();
  const Eigen::VectorXd& b = t.b;
  const Eigen::VectorXd& c = t.c;
  const Eigen::MatrixXd& a = t.a;
  CHECK(a.isLowerTriangular());
  CHECK(a.diagonal().isZero());
  const Eigen::VectorXd c2 = c.array().square(), c3 = c.array().cube(), ac = a * c;
  const double order4[] = {b.sum() - 1.0,          b.dot(c) - 1.0 / 2,
                           b.dot(c2) - 1.0 / 3,    b.dot(ac) - 1.0 / 6,
                           b.dot(c3) - 1.0 / 4,    b.dot(c.cwiseProduct(ac)) - 1.0 / 8,
                           b.dot(a * c2) - 1.0 / 12, b.dot(a * ac) - 1.0 / 24};
  for (const double residual : order4) CHECK(std::abs(residual) < 1e-14);
  CHECK(std::abs(b.dot(c.array().pow(4).matrix()) - 1.0 / 5) > 1e-4);
  const Eigen::VectorXd& d = t.d;
  for (const double residual : {d.sum(), d.dot(c), d.dot(c2), d.dot(ac)}) CHECK(std::abs(residual) < 1e-15);
  CHECK_THAT(d.dot(a * ac), Catch::Matchers::WithinRel(1.0 / 2000, 1e-12));
  // The nodes as the paper prints them (c_2 = B_1, c_13 its last).
  CHECK_THAT(c[1], Catch::Matchers::WithinAbs(0.0271990297818803, 1e-16));
  CHECK_THAT(c[12], Catch::Matchers::WithinAbs(0.9126827615920843, 1e-15));
}

TEST_CASE("LSRK(13,4) has global order 4", "[integrator][convergence][lsrk134]") {
  // 0.37 of the e = 0.3 orbit in n fixed steps (an end point with no symmetry to hide errors).
  // These step counts keep the error between 5e-4 and 8e-7 (measured), far above round-off.
  const double T = 0.37 * kepler_orbit().period();
  std::vector<std::pair<double, double>> points;
  for (const int n : {8, 12, 18, 27, 40}) {
    DenseLsrk134 stepper = fixed_step_lsrk134(T / n);
    stepper.initialize(kepler_start(), 0.0, T / n);
    for (int k = 0; k < n; ++k) stepper.do_step(Kepler2D{});
    REQUIRE(stepper.current_time() == Approx(T).epsilon(1e-14));
    const double error = position_error(stepper.current_state(), stepper.current_time());
    INFO(n << " steps: error " << error);
    points.emplace_back(T / n, error);
  }
  const double order = log_log_slope(points);
  INFO("measured order " << order);
  CHECK(std::abs(order - 4.0) < 0.3);
}

TEST_CASE("LSRK(13,4)'s Hermite dense output has order 3", "[integrator][convergence][lsrk134]") {
  // One step h from perigee read at θh inside it: a 3rd-order interpolant is off by O(h⁴) there,
  // while the end point is off by O(h⁵), so the interpolant's error shows alone. It meets the
  // step's ends: y_n exactly, y_{n+1} to round-off.
  for (const double theta : {0.37, 0.71}) {
    std::vector<std::pair<double, double>> points;
    for (const double h : {0.2, 0.14, 0.1, 0.07}) {
      DenseLsrk134 stepper = fixed_step_lsrk134(h);
      stepper.initialize(kepler_start(), 0.0, h);
      stepper.do_step(Kepler2D{});
      REQUIRE(stepper.current_time() == h);
      State x(4);
      stepper.calc_state(theta * h, x);
      const double error = position_error(x, theta * h);
      INFO("h = " << h << ": error " << error);
      points.emplace_back(h, error);
      stepper.calc_state(h, x);
      CHECK((x - stepper.current_state()).norm() < 1e-15);
      stepper.calc_state(0.0, x);
      CHECK(x == stepper.previous_state());
    }
    const double order = log_log_slope(points) - 1.0;
    INFO("θ = " << theta << ": measured order " << order);
    CHECK(std::abs(order - 3.0) < 0.3);
  }
}

TEST_CASE("LSRK(13,4)'s error estimate has order 4", "[integrator][convergence][lsrk134]") {
  // The estimate h Σ d_i k_i of a 3rd-order solution behaves like h⁴: the power the
  // controller's q = 4 assumes. Read through the step adjuster, which sees each accepted
  // step's estimate and here keeps the step fixed. The estimates span 2e-6 to 9e-9 (measured).
  struct Recording {
    double* error;
    double decrease_step(double dt, double, int) { return dt; }
    double increase_step(double dt, double e, int) {
      *error = e;
      return dt;
    }
    bool check_step_size_limit(double) { return true; }
    double get_max_dt() const { return 0.0; }
  };
  std::vector<std::pair<double, double>> points;
  for (const double h : {0.2, 0.14, 0.1, 0.07, 0.05}) {
    double error = 0.0;
    Lsrk134Dense<ErrorChecker, Recording> stepper(ErrorChecker(1.0, 0.0), Recording{&error});
    stepper.initialize(kepler_start(), 0.0, h);
    stepper.do_step(Kepler2D{});
    INFO("h = " << h << ": estimate " << error);
    points.emplace_back(h, error);
  }
  const double order = log_log_slope(points);
  INFO("measured power of h " << order);
  CHECK(std::abs(order - 4.0) < 0.3);
}

TEST_CASE("LSRK(13,4) makes 12 RHS calls a trial and one more an accepted step", "[integrator][lsrk134]") {
  // Oracle: the method's stages, 2-13 per trial and f at the new point (the next step's first
  // stage) per accepted step, after the first step's own first stage.
  struct Counted {
    long* calls;
    void operator()(const State& x, State& dxdt, double t) const {
      ++*calls;
      Kepler2D{}(x, dxdt, t);
    }
  };
  long calls = 0;
  DenseLsrk134 stepper(ErrorChecker(1e-10, 1e-10), PiStepAdjuster(std::numeric_limits<double>::max()));
  stepper.initialize(kepler_start(), 0.0, 1.0);  // too long a first step: rejections to count
  const int steps = 200;
  for (int k = 0; k < steps; ++k) stepper.do_step(Counted{&calls});
  INFO(stepper.rejected_steps() << " rejected");
  CHECK(stepper.rejected_steps() > 0);
  CHECK(calls == 1 + 12 * (steps + stepper.rejected_steps()) + steps);
}

TEST_CASE("on the full model LSRK(13,4) steps 3.4 times dopri5's step, capped by the axial modes",
          "[integrator][stability][lsrk134]") {
  // The bound on the n = 20 model's reference spectrum: 0.861 s against dopri5's 0.256 s, more
  // than the ratio of their calls per step (13/6), as the stability polynomials show
  // (stability_step_limit; the bound itself is checked against fixed steps in
  // test_stability_limit.cpp). Then one orbit at the Fig. 14 case's 1e-5: no rejected step, S's
  // offset from M within 10 atol of dopri5's run (the same check as dopri5's with and without the
  // limit there), and fewer RHS calls.
  Case c;
  set_case_value(c, "model.type", "full");
  set_case_value(c, "orbit.eccentricity", "0.2");
  const FullModel model = FullModel::from_case(c);
  const double bound = stability_step_limit(StepperKind::lsrk134, model.reference_spectrum());
  const double dopri5_bound = stability_step_limit(StepperKind::dopri5, model.reference_spectrum());
  INFO("bounds: lsrk134 " << bound << " s, dopri5 " << dopri5_bound << " s");
  CHECK(bound / dopri5_bound > 13.0 / 6.0);
  IntegratorSettings s = integrator_settings(c);
  s.rtol = s.atol = 1e-5;
  const State x0 = model.initial_state(0.020943951023931952, 0.0);
  const double orbit = model.parameters().orbit.period();
  WorkCounters work[2];
  State end[2];
  for (const StepperKind kind : {StepperKind::dopri5, StepperKind::lsrk134}) {
    s.stepper = kind;
    const bool ls = kind == StepperKind::lsrk134;
    end[ls] = integrate_observed(model, x0, 0.0, orbit, orbit, s, [](double, const State&) { return true; }, &work[ls]);
  }
  INFO("dopri5 " << to_string(work[0]) << "; lsrk134 " << to_string(work[1]));
  CHECK(work[1].rejected_steps < 1e-3 * work[1].accepted_steps);
  CHECK(work[1].rhs_calls < 0.7 * work[0].rhs_calls);
  const int s_node = model.node_count() - 1;
  const double offset = (end[1].segment<3>(model.position_index(s_node)) - end[0].segment<3>(model.position_index(s_node))).norm();
  INFO("S's offset from M differs by " << offset << " m");
  CHECK(offset < 10 * s.atol);
}
