// The work counters (tether/work_counters.hpp) against independent counts: a system that
// counts its own calls through a pointer to a counter outside it (it is copied by value into
// every integrator, system.hpp), the number of step() calls made, and each method's stage
// structure (calls per trial step), which ties the RHS count to the accepted and rejected
// steps and so checks the rejected count too.
#include <catch2/catch.hpp>
#include <cstdint>

#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/poincare.hpp"
#include "tether/integrator.hpp"

using namespace tether;

namespace {

// x'' = −x, with its Jacobian; every call of f and of J is counted outside the object.
struct CountedOscillator {
  std::int64_t* calls;
  std::int64_t* jacobians;
  Eigen::Index dimension() const { return 2; }
  void operator()(const State& x, State& dxdt, double) const {
    ++*calls;
    dxdt[0] = x[1];
    dxdt[1] = -x[0];
  }
  Matrix jacobian(const State&, double) const {
    ++*jacobians;
    Matrix j(2, 2);
    j << 0.0, 1.0, -1.0, 0.0;
    return j;
  }
  double section(const State& x, double) const { return x[0]; }
};

State start() {
  State x(2);
  x << 1.0, 0.0;
  return x;
}

IntegratorSettings settings_for(StepperKind kind, double initial_step) {
  IntegratorSettings s;
  s.rtol = s.atol = 1e-9;
  s.stepper = kind;
  s.initial_step = initial_step;
  return s;
}

// RHS calls of a run of a accepted and r rejected trial steps from one initialize(), of which
// `interpolated` steps were read by the dense output, from the method's tableau: Dormand-Prince
// 5(4) is FSAL, 1 + 6 per trial; DOP853 1 + 11 per trial + 1 per accepted step (stage 13) + 3
// per interpolated step (its dense output's stages); LSRK(13,4) 1 + 12 per trial + 1 per
// accepted step (f at the new point); RODAS f and ∂f/∂t (one forward
// difference) at each step's start, kept across rejections, and 5 stages per trial.
std::int64_t expected_rhs_calls(StepperKind kind, std::int64_t a, std::int64_t r, std::int64_t interpolated = 0) {
  switch (kind) {
    case StepperKind::dopri5: return 1 + 6 * (a + r);
    case StepperKind::dop853: return 1 + 11 * (a + r) + a + 3 * interpolated;
    case StepperKind::lsrk134: return 1 + 12 * (a + r) + a;
    case StepperKind::rodas: return 2 * a + 5 * (a + r);
    case StepperKind::rkf78: return 13 * (a + r);  // not FSAL: f at the start of every trial
  }
  return -1;
}

}  // namespace

TEST_CASE("DenseIntegrator counts RHS calls, steps and rejections exactly, for every dense stepper",
          "[integrator][work]") {
  for (const StepperKind kind : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134, StepperKind::rodas}) {
    for (const double initial_step : {1e-3, 20.0}) {  // 20: far too large, the first trials fail
      INFO(to_string(kind) << ", initial step " << initial_step);
      std::int64_t calls = 0, jacobians = 0;
      DenseIntegrator<CountedOscillator> integrator(CountedOscillator{&calls, &jacobians},
                                                    settings_for(kind, initial_step));
      integrator.initialize(start(), 0.0);
      std::int64_t steps = 0;
      while (integrator.current_time() < 30.0) {
        integrator.step();
        ++steps;
      }
      const WorkCounters w = integrator.counters();
      CHECK(w.rhs_calls == calls);
      CHECK(w.accepted_steps == steps);
      CHECK(w.rhs_calls == expected_rhs_calls(kind, w.accepted_steps, w.rejected_steps));
      if (initial_step > 1.0) CHECK(w.rejected_steps > 0);
      if (kind == StepperKind::rodas) {
        CHECK(w.jacobian_evaluations == jacobians);
        CHECK(w.jacobian_evaluations == w.accepted_steps);  // one J per step, kept across its rejections
        CHECK(w.factorisations == w.accepted_steps + w.rejected_steps);  // one LU per trial
      } else {
        CHECK(w.jacobian_evaluations == 0);
        CHECK(w.factorisations == 0);
        CHECK(jacobians == 0);
      }
    }
  }
}

TEST_CASE("a trial step cut to max_step before any stage is not a rejection", "[integrator][work]") {
  std::int64_t calls = 0, jacobians = 0;
  IntegratorSettings s = settings_for(StepperKind::dopri5, 1.0);
  s.max_step = 0.01;  // the first trial, 1.0, is cut at once; the tolerance never rejects 0.01
  s.rtol = s.atol = 1e-6;
  DenseIntegrator<CountedOscillator> integrator(CountedOscillator{&calls, &jacobians}, s);
  integrator.initialize(start(), 0.0);
  for (int k = 0; k < 50; ++k) integrator.step();
  const WorkCounters w = integrator.counters();
  CHECK(w.rejected_steps == 0);
  CHECK(w.accepted_steps == 50);
  CHECK(w.rhs_calls == calls);
  CHECK(calls == 1 + 6 * 50);
}

TEST_CASE("a DenseIntegrator's counters add up over restarts", "[integrator][work]") {
  for (const StepperKind kind : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134, StepperKind::rodas}) {
    INFO(to_string(kind));
    std::int64_t calls = 0, jacobians = 0;
    DenseIntegrator<CountedOscillator> integrator(CountedOscillator{&calls, &jacobians}, settings_for(kind, 20.0));
    std::int64_t steps = 0;
    for (int restart = 0; restart < 3; ++restart) {
      integrator.initialize(start(), 0.0);
      for (int k = 0; k < 10; ++k, ++steps) integrator.step();
    }
    const WorkCounters w = integrator.counters();
    CHECK(w.rhs_calls == calls);
    CHECK(w.accepted_steps == steps);
    CHECK(w.rejected_steps > 0);
    CHECK(w.jacobian_evaluations == jacobians);
  }
}

TEST_CASE("integrate_observed reports its work, also when the run fails", "[integrator][work]") {
  for (const StepperKind kind : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134, StepperKind::rodas, StepperKind::rkf78}) {
    INFO(to_string(kind));
    std::int64_t calls = 0, jacobians = 0;
    WorkCounters w;
    // One output interval: RKF78 steps onto the output times, which would cut the first trial.
    integrate_observed(CountedOscillator{&calls, &jacobians}, start(), 0.0, 30.0, 30.0, settings_for(kind, 20.0),
                       [](double, const State&) { return true; }, &w);
    CHECK(w.rhs_calls == calls);
    CHECK(w.accepted_steps > 0);
    CHECK(w.rejected_steps > 0);
    // the output time 30 is read from the dense output of the step that passes it
    CHECK(w.rhs_calls == expected_rhs_calls(kind, w.accepted_steps, w.rejected_steps, 1));

    IntegratorSettings budget = settings_for(kind, 1e-3);
    budget.max_steps = 7;
    calls = 0;
    WorkCounters failed;
    CHECK_THROWS_AS(integrate_observed(CountedOscillator{&calls, &jacobians}, start(), 0.0, 30.0, 30.0, budget,
                                       [](double, const State&) { return true; }, &failed),
                    IntegrationError);
    CHECK(failed.rhs_calls == calls);
    CHECK(failed.accepted_steps == 7);
  }
}

TEST_CASE("analysis results carry the work of their integrations", "[analysis][work]") {
  std::int64_t calls = 0, jacobians = 0;
  const CountedOscillator sys{&calls, &jacobians};
  analysis::PoincareOptions po;
  po.max_crossings = 5;
  const analysis::PoincareResult crossings = analysis::poincare_section(sys, start(), 0.0, settings_for(StepperKind::dopri5, 1e-3), po);
  REQUIRE(crossings.status == analysis::Status::ok);
  CHECK(crossings.work.rhs_calls == calls);
  CHECK(crossings.work.accepted_steps > 0);

  // Two trajectories: each RHS call of the pair is two calls of the system.
  calls = 0;
  analysis::TwoTrajectoryOptions lo;
  lo.total_time = 50.0;
  lo.renormalisation_interval = 1.0;
  const analysis::LyapunovResult pair =
      analysis::largest_lyapunov_two_trajectory(sys, start(), 0.0, settings_for(StepperKind::dopri5, 1e-3), lo);
  REQUIRE(pair.status == analysis::Status::ok);
  CHECK(2 * pair.work.rhs_calls == calls);
  CHECK(pair.work.accepted_steps > 0);
}
