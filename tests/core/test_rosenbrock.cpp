// The Rosenbrock method RODAS (rosenbrock.hpp, integrator.stepper = rodas): its order and its dense output's order on the
// Kepler problem, L-stability on a stiff linear system with a closed-form solution, and the
// full model followed through a slack episode against a tight Dormand-Prince run.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <vector>

#include "tether/case.hpp"
#include "tether/kepler.hpp"
#include "tether/models/full_model.hpp"
#include "tether/integrator.hpp"

#include "kepler_problem.hpp"

using namespace tether;

namespace {

using testing::Kepler2D;
using testing::kepler_state;
const KeplerOrbit orbit = testing::kepler_orbit();

// Least-squares slope of log(error) against log(h).
double slope(const std::vector<double>& h, const std::vector<double>& error) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double x = std::log(h[i]), y = std::log(error[i]);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double n = static_cast<double>(h.size());
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

TEST_CASE("RODAS has global order 4 on the Kepler problem", "[integrator][rosenbrock][convergence]") {
  // 0.37 of an e = 0.3 orbit (no symmetry to hide errors) in n fixed steps; errors from 1e-7 to
  // 4e-11, above round-off (1e-15); coarser steps are outside the asymptotic range (3.8 from 40).
  const double T = 0.37 * orbit.period();
  std::vector<double> h, error;
  for (int n : {80, 160, 320, 640}) {
    auto stepper = DenseRodas<Kepler2D>::make(IntegratorSettings{});
    stepper.initialize(kepler_state(0.0), 0.0, T / n);
    for (int k = 0; k < n; ++k) stepper.step_exactly(Kepler2D{}, T / n);
    h.push_back(T / n);
    error.push_back((stepper.current_state() - kepler_state(T)).head<2>().norm());
  }
  const double order = slope(h, error);
  INFO("measured order " << order << ", errors " << error[0] << " to " << error.back());
  CHECK(std::abs(order - 4.0) < 0.3);
}

TEST_CASE("RODAS's dense output has order 3", "[integrator][rosenbrock][convergence]") {
  // One step of h from the exact state; the interpolant at 0.37 h against the exact orbit: a
  // continuous extension of order 3 has a local error O(h⁴), the step's own end point O(h⁵).
  std::vector<double> h, error;
  for (double step : {0.4, 0.2, 0.1, 0.05}) {
    auto stepper = DenseRodas<Kepler2D>::make(IntegratorSettings{});
    stepper.initialize(kepler_state(0.0), 0.0, step);
    stepper.step_exactly(Kepler2D{}, step);
    State x(4);
    stepper.calc_state(0.37 * step, x);
    h.push_back(step);
    error.push_back((x - kepler_state(0.37 * step)).norm());
  }
  const double order = slope(h, error);
  INFO("measured local order " << order);
  CHECK(std::abs(order - 4.0) < 0.3);
}

TEST_CASE("RODAS steps a stiff linear system by accuracy, not by stability", "[integrator][rosenbrock]") {
  // x' = A x, A block-diagonal: a slow rotation (ω = 1), a damped stiff oscillation like the
  // tether's axial modes scaled up (λ = −4e3 ± 1.2e4 i) and a stiff decay (λ = −1e6). Exact:
  // x(t) = exp(A t) x0, block by block. An explicit method would need |h λ| ≲ 3, i.e. more
  // than 3e6 steps over t = 10; an L-stable one needs only what the slow rotation asks.
  struct Stiff {
    Eigen::Index dimension() const { return 5; }
    Matrix a = [] {
      Matrix m = Matrix::Zero(5, 5);
      m(0, 1) = 1, m(1, 0) = -1;
      m(2, 2) = m(3, 3) = -4e3, m(2, 3) = 1.2e4, m(3, 2) = -1.2e4;
      m(4, 4) = -1e6;
      return m;
    }();
    void operator()(const State& x, State& dx, double) const { dx.noalias() = a * x; }
    Matrix jacobian(const State&, double) const { return a; }
  };
  State x0(5);
  x0 << 1, 0, 1, 1, 1;
  const double t_end = 10.0;
  IntegratorSettings s;
  s.rtol = s.atol = 1e-8;
  auto stepper = DenseRodas<Stiff>::make(s);
  stepper.initialize(x0, 0.0, 1e-6);
  long steps = 0;
  while (stepper.current_time() < t_end) {
    stepper.do_step(Stiff{});
    ++steps;
  }
  State x(5);
  stepper.calc_state(t_end, x);
  // Exact: the rotation by t_end; the stiff parts have decayed to below 1e-300.
  State exact = State::Zero(5);
  exact[0] = std::cos(t_end), exact[1] = -std::sin(t_end);
  INFO("steps " << steps << ", error " << (x - exact).lpNorm<Eigen::Infinity>());
  CHECK(steps < 2000);
  // Global error of a tolerance-1e-8 run over 1.6 periods: a hundred local errors at most.
  CHECK((x - exact).lpNorm<Eigen::Infinity>() < 1e-6);
}

TEST_CASE("RODAS follows the full model through slack episodes and converges", "[integrator][rosenbrock]") {
  // n = 5, S thrown toward M at 2 m/s: the segments go slack and snap taut again, over and over,
  // in the first 100 s. J is that of the branch at each step's start, so a step across a switch
  // is carried by the error control (rejected until its error is small), not by the
  // linearisation. Oracle: a Dormand-Prince run at 1e-12. Across a kink a controlled step's
  // error falls at worst like tol^(1/2) (order 1 in h), so three decades of tolerance must cut
  // the error at least 30-fold (measured: 240-fold, 1.6e-4 m at 1e-6 to 6.9e-7 m at 1e-9).
  Case c;
  set_case_value(c, "model.type", "full");
  set_case_value(c, "model.nodes", "5");
  const FullModel model = FullModel::from_case(c);
  State x0 = model.initial_state(0.0, 0.0);
  const int sub = model.node_count() - 1;
  x0.segment<3>(model.velocity_index(sub)) -= 2.0 * model.relative_position(x0, sub).normalized();
  const double t_end = 100.0;
  IntegratorSettings tight;
  tight.rtol = tight.atol = 1e-12;
  const State reference = integrate_observed(model, x0, 0.0, t_end, t_end, tight, [](double, const State&) { return true; });
  const auto relative = Eigen::seqN(3, 3 * (model.node_count() - 1));  // ρ_1 .. ρ_S [m]
  std::vector<double> errors;
  for (double tol : {1e-6, 1e-9}) {
    IntegratorSettings s;
    s.rtol = s.atol = tol;
    auto stepper = DenseRodas<FullModel>::make(s);
    stepper.initialize(x0, 0.0, 1e-3);
    long slack_steps = 0;
    while (stepper.current_time() < t_end) {
      stepper.do_step(model);
      slack_steps += (model.tensions(stepper.current_state()).array() <= 0.0).any();
    }
    CHECK(slack_steps > 100);  // the run really spends time slack
    State x(x0.size());
    stepper.calc_state(t_end, x);
    errors.push_back((x - reference)(relative).lpNorm<Eigen::Infinity>());
  }
  INFO("position error " << errors[0] << " m at 1e-6, " << errors[1] << " m at 1e-9");
  CHECK(errors[1] < errors[0] / 30.0);
}

// The full model seen without its own solver of W: RODAS then factorises the sparse J with KLU.
struct GeneralSolverOnly {
  FullModel model;
  Eigen::Index dimension() const { return model.dimension(); }
  void operator()(const State& x, State& dxdt, double t) const { model(x, dxdt, t); }
  FullModel::SparseMatrix jacobian(const State& x, double t) const { return model.jacobian(x, t); }
};

// The same with a solver of W that linearises but always declines to factorise: every step
// falls back to KLU, as a nearly singular pivot makes it.
struct DecliningSolver : GeneralSolverOnly {
  struct ShiftedSolver {
    bool linearise(const DecliningSolver&, const State&, double) { return true; }
    bool factorise(double) { return false; }
    void solve(State&) const { FAIL("a declined factorisation was used"); }
  };
};

TEST_CASE("RODAS on the full model: its structured solver of W and KLU give the same solution", "[integrator][rosenbrock]") {
  // n = 5: two orbits of the pitch libration, and 200 s with S thrown at M at 2 m/s (slack
  // episodes, as above). The solvers differ by rounding (full_model_jacobian's test), so:
  // - with the same fixed steps the runs end within rounding of each other, amplified by the
  //   flow: bound 1e-10 of the tether's 1e4 m scale (measured 1.7e-8 m and 2.9e-8 m; with
  //   heating 1.8e-8 and 3.6e-8 m);
  // - adaptive at 1e-8 on the libration, the controller's choices differ continuously, so the
  //   runs differ by their own global errors: each within 10× the other's error against a
  //   1e-12 Dormand-Prince run, or 1e-12 of the scale (measured 4.9e-8 against 5.1e-8 m; with
  //   heating 3.9e-7 against 4.6e-7 m). This only catches gross errors (error control would
  //   carry a slightly wrong J): the fixed-step comparison is the oracle. Not through the
  //   slack episodes, where an adaptive run's error is set by where its steps happen to fall
  //   at the snaps: there two equally valid runs differed 7× (8.1e-6 against 5.8e-5 m) and,
  //   in the x86-64 baseline build with heating, 13× (8.8e-4 against 6.6e-5 m).
  // A solver that declines hands each step to KLU: the same bits as KLU's own run, and one
  // linearisation counted per step.
  // Each run also with heating, whose temperatures the structured solver eliminates first:
  // they are held to the same bounds on their own scale (the start's, 2.9e2 K; measured with
  // fixed steps 6.4e-11 K and 8.0e-12 K apart; adaptive errors 1.8e-8 against 1.9e-8 K).
  static_assert(HasShiftedSolver<FullModel> && !HasShiftedSolver<GeneralSolverOnly> && HasShiftedSolver<DecliningSolver>);
  for (const bool heated : {false, true}) {
    for (const double throw_speed : {0.0, 2.0}) {
      Case c;
      set_case_value(c, "model.type", "full");
      set_case_value(c, "model.nodes", "5");
      c.environment.heating = heated;
      const FullModel model = FullModel::from_case(c);
      const GeneralSolverOnly general{model};
      const DecliningSolver declining{{model}};
      State x0 = model.initial_state(0.1, 0.0);
      const int sub = model.node_count() - 1;
      x0.segment<3>(model.velocity_index(sub)) -= throw_speed * model.relative_position(x0, sub).normalized();
      const double t_end = throw_speed > 0.0 ? 200.0 : 2.0 * model.parameters().orbit.period();
      const auto relative = Eigen::seqN(3, 3 * (model.node_count() - 1));  // ρ_1 .. ρ_S [m]
      const double scale = x0(relative).lpNorm<Eigen::Infinity>();
      const auto temperatures = Eigen::seqN(6 * model.node_count(), heated ? model.segment_count() : 0);
      const double temperature_scale = heated ? x0(temperatures).lpNorm<Eigen::Infinity>() : 0.0;
      INFO("S thrown at " << throw_speed << " m/s" << (heated ? ", heating on" : ""));
      IntegratorSettings s;
      s.rtol = s.atol = 1e-8;
      auto structured = DenseRodas<FullModel>::make(s);
      auto klu = DenseRodas<GeneralSolverOnly>::make(s);
      auto fallback = DenseRodas<DecliningSolver>::make(s);
      structured.initialize(x0, 0.0, 1e-2);
      klu.initialize(x0, 0.0, 1e-2);
      fallback.initialize(x0, 0.0, 1e-2);
      const double h = throw_speed > 0.0 ? 0.05 : 5.0;
      const int steps = static_cast<int>(t_end / h);
      for (int k = 0; k < steps; ++k) {
        structured.step_exactly(model, h);
        klu.step_exactly(general, h);
        fallback.step_exactly(declining, h);
      }
      CHECK((structured.current_state() - klu.current_state())(relative).lpNorm<Eigen::Infinity>() < 1e-10 * scale);
      if (heated)
        CHECK((structured.current_state() - klu.current_state())(temperatures).lpNorm<Eigen::Infinity>() <
              1e-10 * temperature_scale);
      CHECK(structured.current_state() != klu.current_state());  // the structured path did run
      CHECK(fallback.current_state() == klu.current_state());
      CHECK(fallback.jacobian_evaluations() == steps);
      CHECK(fallback.factorisations() == steps);

      if (throw_speed > 0.0) continue;
      IntegratorSettings tight;
      tight.rtol = tight.atol = 1e-12;
      const State reference =
          integrate_observed(model, x0, 0.0, t_end, t_end, tight, [](double, const State&) { return true; });
      structured.initialize(x0, 0.0, 1e-2);
      klu.initialize(x0, 0.0, 1e-2);
      while (structured.current_time() < t_end) structured.do_step(model);
      while (klu.current_time() < t_end) klu.do_step(general);
      State xs(x0.size()), xk(x0.size());
      structured.calc_state(t_end, xs);
      klu.calc_state(t_end, xk);
      const double error_structured = (xs - reference)(relative).lpNorm<Eigen::Infinity>();
      const double error_klu = (xk - reference)(relative).lpNorm<Eigen::Infinity>();
      INFO("errors against the reference: structured " << error_structured << " m, KLU " << error_klu << " m");
      CHECK(error_structured < 10.0 * std::max(error_klu, 1e-12 * scale));
      CHECK(error_klu < 10.0 * std::max(error_structured, 1e-12 * scale));
      if (!heated) continue;
      const double heat_error_structured = (xs - reference)(temperatures).lpNorm<Eigen::Infinity>();
      const double heat_error_klu = (xk - reference)(temperatures).lpNorm<Eigen::Infinity>();
      INFO("temperature errors: structured " << heat_error_structured << " K, KLU " << heat_error_klu << " K");
      CHECK(heat_error_structured < 10.0 * std::max(heat_error_klu, 1e-12 * temperature_scale));
      CHECK(heat_error_klu < 10.0 * std::max(heat_error_structured, 1e-12 * temperature_scale));
    }
  }
}

TEST_CASE("integrator.stepper = rodas is refused for a system without a Jacobian", "[integrator][rosenbrock]") {
  struct Decay {
    Eigen::Index dimension() const { return 1; }
    void operator()(const State& x, State& dx, double) const { dx = -x; }
  };
  IntegratorSettings s;
  s.stepper = StepperKind::rodas;
  State x0 = State::Ones(1);
  CHECK_FALSE(has_dense_output<Decay>(StepperKind::rodas));
  CHECK(has_dense_output<FullModel>(StepperKind::rodas));
  CHECK_THROWS_WITH(integrate_observed(Decay{}, x0, 0.0, 1.0, 0.5, s, [](double, const State&) { return true; }),
                    Catch::Contains("rodas needs the system's Jacobian"));
}
