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
using testing::log_log_slope;
State kepler_start() { return testing::kepler_state(0.0); }

// Held at the fixed step h: tolerances so loose that every step is accepted, and a step limit
// of h that the controller's growth reaches from the first step on.
DenseLsrk134 fixed_step_lsrk134(double h) { return DenseLsrk134(ErrorChecker(1e10, 0.0), PiStepAdjuster(h)); }

}  // namespace

TEST_CASE("LSRK(13,4)'s tableau has order 4 and its error estimate order 3", "[integrator][lsrk134]") {
  // Oracle: Butcher's order conditions (Hairer, Nørsett & Wanner I, §II.2), on the tableau the
  // 2N coefficients define. The published 16 digits meet those of order 4 to a few 1e-16; an
  // order-5 condition fails, so the order is exactly 4. The estimate's weights b − d meet those
  // of order 3 (d·1, d·c, d·c², d·ac = 0), with d·a²c = 1/2000 (lsrk134.hpp).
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
  // The nodes c_2..c_13 as published (16 digits), against c = a 1 of the derived tableau.
  const double published[] = {0.0271990297818803, 0.0952594339119365, 0.1266450286591127, 0.1825883045699772,
                              0.3737511439063931, 0.5301279418422206, 0.5704177433952291, 0.5885784947099155,
                              0.6160769826246714, 0.6223252334314046, 0.6897593128753419, 0.9126827615920843};
  CHECK(c[0] == 0.0);
  for (int i = 1; i < 13; ++i) CHECK_THAT(c[i], Catch::Matchers::WithinAbs(published[i - 1], 1e-15));
}

TEST_CASE("LSRK(13,4) has order 4 on a quadrature, where only its nodes and weights count",
          "[integrator][convergence][lsrk134]") {
  // y' = cos t, y = sin t: each stage's f depends on its time t_n + c_i h alone, so the global
  // error is that of the quadrature rule (b, c), of order 4 (b·c⁴ ≠ 1/5 above); a stage at the
  // wrong time shows here, not on the autonomous Kepler problem. These steps keep the error
  // between 2e-7 and 2e-10 (measured).
  struct Cosine {
    Eigen::Index dimension() const { return 1; }
    void operator()(const State&, State& dydt, double t) const { dydt[0] = std::cos(t); }
  };
  const double T = 4.0;
  std::vector<std::pair<double, double>> points;
  for (const int n : {4, 6, 9, 13, 19}) {
    DenseLsrk134 stepper = fixed_step_lsrk134(T / n);
    stepper.initialize(State::Zero(1), 0.0, T / n);
    for (int k = 0; k < n; ++k) stepper.do_step(Cosine{});
    const double error = std::abs(stepper.current_state()[0] - std::sin(stepper.current_time()));
    INFO(n << " steps: error " << error);
    points.emplace_back(T / n, error);
  }
  const double order = log_log_slope(points);
  INFO("measured order " << order);
  CHECK(std::abs(order - 4.0) < 0.3);
}

TEST_CASE("LSRK(13,4) has global order 4", "[integrator][convergence][lsrk134]") {
  // 0.37 of the e = 0.3 orbit in n fixed steps (testing::fixed_step_order). These step counts
  // keep the error between 5e-4 and 8e-7 (measured), far above round-off.
  const double order = testing::fixed_step_order(fixed_step_lsrk134, {8, 12, 18, 27, 40});
  INFO("measured order " << order);
  CHECK(std::abs(order - 4.0) < 0.3);
}

TEST_CASE("LSRK(13,4)'s Hermite dense output has order 3", "[integrator][convergence][lsrk134]") {
  // A cubic Hermite interpolant, off by O(h⁴) inside a step whose end point is off by O(h⁵)
  // (testing::dense_output_order, which also checks that it meets the step's ends).
  for (const double theta : {0.37, 0.71}) {
    const double order = testing::dense_output_order(fixed_step_lsrk134, {0.2, 0.14, 0.1, 0.07}, theta);
    INFO("θ = " << theta << ": measured order " << order);
    CHECK(std::abs(order - 3.0) < 0.3);
  }
}

TEST_CASE("LSRK(13,4)'s error estimate has order 4", "[integrator][convergence][lsrk134]") {
  // The estimate h Σ d_i k_i of a 3rd-order solution behaves like h⁴: the power the
  // controller's q = 4 assumes. Read through the step adjuster, which sees each accepted
  // step's estimate and here keeps the step fixed. The estimates span 2e-6 to 9e-9 (measured).
  std::vector<std::pair<double, double>> points;
  for (const double h : {0.2, 0.14, 0.1, 0.07, 0.05}) {
    double error = 0.0;
    Lsrk134Dense<ErrorChecker, testing::RecordingAdjuster> stepper(ErrorChecker(1.0, 0.0),
                                                                   testing::RecordingAdjuster{&error});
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

TEST_CASE("on the full model LSRK(13,4)'s step is capped by the axial modes at 3.4 times dopri5's",
          "[integrator][stability][lsrk134]") {
  // The bound on the n = 20 model's reference spectrum: 0.861 s against dopri5's 0.256 s
  // (stability_step_limit, from the polynomials measured on the steppers; a direct scan of |R|
  // by the 2N recursion in numpy gave 0.8608 and 0.2564, results/BENCHMARKS.md), more than the
  // ratio of their calls per step (13/6). Then one orbit at the Fig. 14 case's 1e-5 against
  // dopri5 at 1e-8: no rejected step, S's offset from M within 10 atol (the tether's damped
  // dynamics do not accumulate the local errors: the same bound as dopri5's with and without
  // the limit in test_stability_limit.cpp), and fewer RHS calls than dopri5 at 1e-5.
  Case c;
  set_case_value(c, "model.type", "full");
  set_case_value(c, "orbit.eccentricity", "0.2");
  const FullModel model = FullModel::from_case(c);
  const double bound = stability_step_limit(StepperKind::lsrk134, model.reference_spectrum());
  const double dopri5_bound = stability_step_limit(StepperKind::dopri5, model.reference_spectrum());
  INFO("bounds: lsrk134 " << bound << " s, dopri5 " << dopri5_bound << " s");
  CHECK_THAT(bound, Catch::Matchers::WithinRel(0.8608, 1e-3));
  CHECK_THAT(dopri5_bound, Catch::Matchers::WithinRel(0.2564, 1e-3));
  CHECK(bound / dopri5_bound > 13.0 / 6.0);
  const State x0 = model.initial_state(0.020943951023931952, 0.0);
  const double orbit = model.parameters().orbit.period();
  const auto run = [&](StepperKind kind, double tolerance, WorkCounters& work) {
    IntegratorSettings s = integrator_settings(c);
    s.stepper = kind;
    s.rtol = s.atol = tolerance;
    return integrate_observed(model, x0, 0.0, orbit, orbit, s, [](double, const State&) { return true; }, &work);
  };
  WorkCounters reference_work, dopri5_work, work;
  const State reference = run(StepperKind::dopri5, 1e-8, reference_work);
  run(StepperKind::dopri5, 1e-5, dopri5_work);
  const State end = run(StepperKind::lsrk134, 1e-5, work);
  INFO("dopri5 at 1e-5 " << to_string(dopri5_work) << "; lsrk134 " << to_string(work));
  CHECK(work.rejected_steps < 1e-3 * work.accepted_steps);
  CHECK(work.rhs_calls < 0.7 * dopri5_work.rhs_calls);
  const int s_node = model.node_count() - 1;
  const auto offset = [&](const State& x) { return x.segment<3>(model.position_index(s_node)); };
  INFO("S's offset from M differs from dopri5's at 1e-8 by " << (offset(end) - offset(reference)).norm() << " m");
  CHECK((offset(end) - offset(reference)).norm() < 10 * 1e-5);
}
