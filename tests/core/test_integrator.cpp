// The steppers' orders of accuracy (and DOP853's dense output's), measured against the
// closed-form Kepler orbit, and the error measure of their step-size control against Odeint's own.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <utility>
#include <vector>

#include "tether/constants.hpp"
#include "tether/integrator.hpp"
#include "tether/kepler.hpp"

#include "kepler_problem.hpp"

using namespace tether;

namespace {

using testing::Kepler2D;
using testing::kepler_orbit;
using testing::log_log_slope;
using testing::RecordingAdjuster;
State kepler_start() { return testing::kepler_state(0.0); }

// Position error after 0.37 of an e = 0.3 orbit (an end point with no symmetry to hide
// errors), with n fixed steps; the exact answer comes from Kepler's equation.
template <class Stepper>
double fixed_step_error(int n, double& h) {
  const auto orbit = kepler_orbit();
  State s = kepler_start();
  const double T = 0.37 * orbit.period();
  h = T / n;
  Stepper stepper;
  odeint::integrate_n_steps(stepper, Kepler2D{}, s, 0.0, h, n);
  const auto end = orbit.state(orbit.true_anomaly_at(T, 0.0));
  return std::hypot(s[0] - end.position.x(), s[1] - end.position.y());
}

// The measured order: the slope of log(error) against log(h) over these step counts.
template <class Stepper>
double measured_order(const std::vector<int>& step_counts) {
  std::vector<std::pair<double, double>> points;
  for (int n : step_counts) {
    double h = 0.0;
    const double error = fixed_step_error<Stepper>(n, h);
    points.emplace_back(h, error);
  }
  return log_log_slope(points);
}

// DOP853 held at the fixed step h: tolerances so loose that every step is accepted, and a
// step limit of h that the controller's growth reaches from the first step on.
DenseDop853 fixed_step_dop853(double h) { return DenseDop853(ErrorChecker(1e10, 0.0), PiStepAdjuster(h)); }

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

TEST_CASE("Dormand-Prince 8(5,3) has global order 8", "[integrator][convergence]") {
  // As for RKF78: 0.37 of the e = 0.3 orbit in n fixed steps. These step counts keep the
  // error between 9e-7 and 5e-12 (measured), above round-off (1e-15).
  const double order = testing::fixed_step_order(fixed_step_dop853, {6, 9, 13, 19, 27});
  INFO("measured order " << order);
  CHECK(std::abs(order - 8.0) < 0.3);
}

TEST_CASE("DOP853's dense output has order 7", "[integrator][convergence]") {
  // An order-7 continuous extension, off by O(h^8) inside a step, whose end point is off by
  // O(h^9) (testing::dense_output_order). These steps keep the error between 2e-8 and 2e-12
  // (measured), above round-off (1e-15).
  for (const double theta : {0.37, 0.71}) {
    const double order = testing::dense_output_order(fixed_step_dop853, {0.4, 0.28, 0.2, 0.14}, theta);
    INFO("θ = " << theta << ": measured order " << order);
    CHECK(std::abs(order - 7.0) < 0.3);
  }
}

TEST_CASE("DOP853 pays for its dense output only on the steps it interpolates", "[integrator]") {
  // Oracle: the call count of the method, 1 (the first stage) + 11 per trial + 1 per accepted
  // step, and 3 more (stages 14-16) per interpolated step; and the steps themselves do not
  // depend on which are interpolated: the same bits at the end either way.
  struct Counted {
    long* calls;
    void operator()(const State& x, State& dxdt, double t) const {
      ++*calls;
      Kepler2D{}(x, dxdt, t);
    }
  };
  State end[2];
  for (const bool interpolate : {false, true}) {
    long calls = 0;
    DenseDop853 stepper(ErrorChecker(1e-10, 1e-10), PiStepAdjuster(std::numeric_limits<double>::max()));
    stepper.initialize(kepler_start(), 0.0, 1e-2);
    const int steps = 200;
    State x(4);
    for (int k = 0; k < steps; ++k) {
      stepper.do_step(Counted{&calls});
      if (interpolate) {
        stepper.calc_state(0.5 * (stepper.previous_time() + stepper.current_time()), x);
        stepper.calc_state(stepper.previous_time(), x);  // the second read of a step costs nothing
      }
    }
    const long trials = steps + stepper.rejected_steps();
    INFO("interpolated: " << interpolate << ", " << stepper.rejected_steps() << " rejected");
    CHECK(calls == 1 + 11 * trials + steps + (interpolate ? 3 * steps : 0));
    end[interpolate] = stepper.current_state();
  }
  CHECK(end[0] == end[1]);
}

TEST_CASE("DOP853's error estimate has order 8", "[integrator][convergence]") {
  // Hairer's combined estimate ‖e5‖² / sqrt(‖e5‖² + 0.01 ‖e3‖²), with ‖e5‖ ~ h^6 and
  // ‖e3‖ ~ h^4, behaves like h^8 for small h: the power the controller's q = 8 assumes. A
  // wrong weight in e5 or e3 changes its power of h. Read through the step adjuster, which
  // sees each accepted step's estimate; here it keeps the step fixed. One step from perigee;
  // the estimates span 2e-8 to 3e-13, far above round-off (the stages' sums ~1e-16).
  std::vector<std::pair<double, double>> points;
  for (const double h : {0.4, 0.28, 0.2, 0.14, 0.1}) {
    double error = 0.0;
    Dop853Dense<ErrorChecker, RecordingAdjuster> stepper(ErrorChecker(1.0, 0.0), RecordingAdjuster{&error});
    stepper.initialize(kepler_start(), 0.0, h);
    stepper.do_step(Kepler2D{});
    INFO("h = " << h << ": estimate " << error);
    REQUIRE(stepper.current_time() == h);
    points.emplace_back(h, error);
  }
  const double order = log_log_slope(points);
  INFO("measured power of h " << order);
  CHECK(std::abs(order - 8.0) < 0.3);
}

TEST_CASE("DenseIntegrator runs the stepper it is given, and refuses one without dense output", "[integrator]") {
  // Oracle: the exact orbit. Each dense stepper ends within 100 tol of it after one orbit;
  // rkf78 has no dense output and is refused with the words that are allowed.
  const double T = kepler_orbit().period();
  for (const StepperKind kind : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134}) {
    IntegratorSettings s;
    s.rtol = s.atol = 1e-10;
    s.stepper = kind;
    State x(4);
    integrate_observed(Kepler2D{}, kepler_start(), 0.0, T, T, s, [&](double, const State& at) {
      x = at;
      return true;
    });
    INFO(to_string(kind) << ": error " << (x - kepler_start()).norm());
    CHECK((x - kepler_start()).norm() < 1e-8);
  }
  IntegratorSettings rkf;
  rkf.stepper = StepperKind::rkf78;
  CHECK_THROWS_WITH(DenseIntegrator<Kepler2D>(Kepler2D{}, rkf),
                    "integrator.stepper = rkf78 has no dense output: expected one of dopri5 | dop853 | lsrk134 | rodas");
  CHECK(has_dense_output<Kepler2D>(StepperKind::dop853));
  CHECK_FALSE(has_dense_output<Kepler2D>(StepperKind::rkf78));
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

TEST_CASE("all_finite agrees with Eigen's allFinite, also where the sum overflows", "[integrator]") {
  constexpr double inf = std::numeric_limits<double>::infinity(), big = std::numeric_limits<double>::max();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Sizes around Eigen's packet and unrolling widths, a bad value at each position.
  for (const Eigen::Index n : {1, 3, 4, 9, 17556}) {
    State x = State::LinSpaced(n, -1.0, 1.0);
    CHECK(all_finite(x));
    for (const double bad : {nan, inf, -inf})
      for (const Eigen::Index at : {Eigen::Index{0}, n / 2, n - 1}) {
        State y = x;
        y[at] = bad;
        CHECK_FALSE(all_finite(y));
        CHECK_FALSE(y.allFinite());
      }
    if (n > 1) {
      x.setConstant(big);  // finite, with a sum of +inf
      CHECK(all_finite(x) == x.allFinite());
      CHECK(all_finite(x));
      x[n - 1] = -big;  // still finite; the sum may stay finite or overflow
      CHECK(all_finite(x));
      x[0] = inf;
      x[n - 1] = -inf;  // the sum is NaN
      CHECK(all_finite(x) == x.allFinite());
      CHECK_FALSE(all_finite(x));
    }
  }
}

TEST_CASE("an exhausted step budget stops every stepper with a clear failure, not a hang", "[integrator]") {
  // Oracle: max_step = 1e-3 over 10 time units needs 10^4 steps; a budget of 500 runs out
  // near t = 0.5, and a budget of 2 * 10^4 does not.
  IntegratorSettings s;
  s.max_step = 1e-3;
  s.max_steps = 500;
  for (const StepperKind stepper : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134, StepperKind::rkf78}) {
    s.stepper = stepper;
    try {
      integrate_observed(Kepler2D{}, kepler_start(), 0.0, 10.0, 1.0, s, [](double, const State&) { return true; });
      FAIL("expected an IntegrationError");
    } catch (const IntegrationError& e) {
      CHECK_THAT(e.what(), Catch::Contains("step budget exhausted: 500 steps taken (integrator.max_steps)"));
      CHECK(e.time() == Approx(0.5).margin(0.01));
    }
  }
  for (const StepperKind stepper : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134}) {
    s.stepper = stepper;
    DenseIntegrator<Kepler2D> dense(Kepler2D{}, s);
    dense.initialize(kepler_start(), 0.0);
    for (int k = 0; k < 500; ++k) dense.step();
    CHECK_THROWS_WITH(dense.step(), Catch::Contains("step budget exhausted"));
    dense.initialize(kepler_start(), 0.0);  // a restart has the whole budget again
    CHECK_NOTHROW(dense.step());
  }
  s.stepper = StepperKind::dopri5;
  s.max_steps = 20000;
  CHECK_NOTHROW(integrate_observed(Kepler2D{}, kepler_start(), 0.0, 10.0, 1.0, s,
                                   [](double, const State&) { return true; }));
}

TEST_CASE("steps that stay below the spacing of doubles at t stop with a clear failure", "[integrator]") {
  // Oracle: x' = −sign(x) reaches x = 0 at t0 + 1e-3 and slides there; each step across the
  // jump of f has an error estimate of about its length, accepted only below atol = 1e-12,
  // far less than the spacing of doubles at t0 = 1e12 (1.2e-4). Without the check the
  // controller spends the whole step budget on steps that do not move t; with it, 1000 such
  // steps in a row end the run.
  struct Relay {
    Eigen::Index dimension() const { return 1; }
    void operator()(const State& x, State& dxdt, double) const { dxdt[0] = x[0] > 0.0 ? -1.0 : 1.0; }
  };
  IntegratorSettings s;
  s.rtol = s.atol = 1e-12;
  s.initial_step = 1e-4;
  s.max_steps = 100000;  // without the check: "step budget exhausted", soon
  const double t0 = 1e12;
  for (const StepperKind stepper : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134}) {
    s.stepper = stepper;
    DenseIntegrator<Relay> dense(Relay{}, s);
    dense.initialize(State::Constant(1, 1e-3), t0);
    try {
      for (;;) dense.step();
    } catch (const IntegrationError& e) {
      CHECK_THAT(e.what(), Catch::Contains("the step size stayed below the spacing of doubles at t for 1000 steps"));
      CHECK(std::abs(e.time() - t0) < 1e-2);
      CHECK(dense.counters().accepted_steps < 10000);
    }
  }
}

TEST_CASE("an output sample count past any long is refused, not cast", "[integrator]") {
  IntegratorSettings s;
  CHECK_THROWS_WITH(integrate_observed(Kepler2D{}, kepler_start(), 0.0, 1.0, 1e-300, s,
                                       [](double, const State&) { return true; }),
                    "output sample count out of range");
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

TEST_CASE("ErrorChecker: the tangent tolerance measures the trailing components on their own", "[integrator]") {
  // Oracle: Odeint's default checker on each part, at its own tolerances; the measure is
  // their maximum. Without a tangent tolerance the offset changes nothing.
  namespace odeint = boost::numeric::odeint;
  using Reference = odeint::default_error_checker<double, odeint::vector_space_algebra, odeint::default_operations>;
  IntegratorSettings s;
  s.atol = 1e-9;
  s.rtol = 1e-7;
  s.tangent_offset = 4;
  const ErrorChecker same(s);
  s.tangent_tolerance = 1e-5;
  const ErrorChecker split(s);
  s.tangent_offset = 0;  // not a tangent flow: the tolerance does not apply
  const ErrorChecker untouched(s);
  s.tangent_offset = 9;  // no components from there on: nothing to loosen
  const ErrorChecker past_the_end(s);
  const Reference head(1e-9, 1e-7), tail(1e-5, 1e-5);
  odeint::vector_space_algebra algebra;
  std::srand(11);
  for (int trial = 0; trial < 50; ++trial) {
    const State x = State::Random(9) * 1e3, dxdt = State::Random(9), err = State::Random(9) * 1e-6;
    const double dt = 0.37;
    State e_head = err.head(4), e_tail = err.tail(5), e_all = err;
    const State x_head = x.head(4), x_tail = x.tail(5), f_head = dxdt.head(4), f_tail = dxdt.tail(5);
    const double expected = std::max(head.error(algebra, x_head, f_head, e_head, dt),
                                     tail.error(algebra, x_tail, f_tail, e_tail, dt));
    CHECK(split.error(algebra, x, dxdt, err, dt) == expected);
    CHECK(same.error(algebra, x, dxdt, err, dt) == head.error(algebra, x, dxdt, e_all, dt));
    CHECK(untouched.error(algebra, x, dxdt, err, dt) == same.error(algebra, x, dxdt, err, dt));
    CHECK(past_the_end.error(algebra, x, dxdt, err, dt) == same.error(algebra, x, dxdt, err, dt));
  }
}

TEST_CASE("ErrorChecker: a tangent block is measured per column, relative to the column's norm", "[integrator]") {
  // Oracle: Odeint's default checker on each column of Q divided by its 2-norm, at the
  // tangent atol and rtol (the trajectory's, or the tangent tolerance), the head at the
  // trajectory's and the 2 trailing components at the tangent's; the measure is their
  // maximum. n = 3 and 5 states, k = 1-5 columns (the rows-of-4 path, its tail, and the
  // general one), both layouts. The measure divides in another order than the reference:
  // a relative bound of a few roundings. Scaling column c by 2^(10c) (exact in binary) must
  // leave the block's measure unchanged bit for bit, which a mix-up of the layouts would not.
  namespace odeint = boost::numeric::odeint;
  using Catch::Matchers::WithinRel;
  using Reference = odeint::default_error_checker<double, odeint::vector_space_algebra, odeint::default_operations>;
  odeint::vector_space_algebra algebra;
  std::srand(12);
  for (const Eigen::Index n : {3, 5}) {
    for (Eigen::Index k = 1; k <= 5; ++k) {
      for (const bool transposed : {false, true}) {
        for (const double tangent_tolerance : {0.0, 1e-5}) {
          IntegratorSettings s;
          s.atol = 1e-9;
          s.rtol = 1e-7;
          s.tangent_offset = n;
          s.tangent_count = k;
          s.tangent_transposed = transposed;
          s.tangent_tolerance = tangent_tolerance;
          const ErrorChecker checker(s);
          const double t_atol = tangent_tolerance > 0.0 ? tangent_tolerance : s.atol;
          const double t_rtol = tangent_tolerance > 0.0 ? tangent_tolerance : s.rtol;
          const Reference head(s.atol, s.rtol), tangent(t_atol, t_rtol);
          const auto at = [&](Eigen::Index c, Eigen::Index i) { return n + (transposed ? c + k * i : i + n * c); };
          const Eigen::Index size = n + n * k + 2;
          const double dt = 0.37;
          for (int trial = 0; trial < 5; ++trial) {
            State x = State::Random(size) * 1e3, dxdt = State::Random(size), err = State::Random(size) * 1e-6;
            for (Eigen::Index c = 0; c < k; ++c)  // columns of different sizes
              for (Eigen::Index i = 0; i < n; ++i) x[at(c, i)] *= std::pow(10.0, static_cast<double>(c + trial));
            State x_h = x.head(n), f_h = dxdt.head(n), e_h = err.head(n), x_t = x.tail(2), f_t = dxdt.tail(2),
                  e_t = err.tail(2);
            const double outside = std::max(head.error(algebra, x_h, f_h, e_h, dt), tangent.error(algebra, x_t, f_t, e_t, dt));
            double block = 0.0;
            for (Eigen::Index c = 0; c < k; ++c) {
              State xc(n), fc(n), ec(n);
              for (Eigen::Index i = 0; i < n; ++i) {
                xc[i] = x[at(c, i)];
                fc[i] = dxdt[at(c, i)];
                ec[i] = err[at(c, i)];
              }
              const double norm = xc.norm();
              State xs = xc / norm, fs = fc / norm, es = ec / norm;
              block = std::max(block, tangent.error(algebra, xs, fs, es, dt));
            }
            CHECK_THAT(checker.error(algebra, x, dxdt, err, dt), WithinRel(std::max(outside, block), 1e-14));
            // The block alone: no error outside it, so the block's measure is the result.
            State e_block = State::Zero(size);
            e_block.segment(n, n * k) = err.segment(n, n * k);
            const double measured = checker.error(algebra, x, dxdt, e_block, dt);
            CHECK_THAT(measured, WithinRel(block, 1e-14));
            State x2 = x, f2 = dxdt, e2 = e_block;
            for (Eigen::Index c = 0; c < k; ++c) {
              for (Eigen::Index i = 0; i < n; ++i) {
                for (State* v : {&x2, &f2, &e2}) (*v)[at(c, i)] *= std::ldexp(1.0, static_cast<int>(10 * c));
              }
            }
            CHECK(checker.error(algebra, x2, f2, e2, dt) == measured);
            // A zero block (zero error too) measures 0 there, not 0/0.
            for (State* v : {&x, &dxdt, &err}) v->segment(n, n * k).setZero();
            CHECK(checker.error(algebra, x, dxdt, err, dt) == outside);
          }
          // A block that does not fit (a longer count than the state holds) is measured per
          // component, as the trajectory, at the tangent tolerance: nothing goes unmeasured.
          IntegratorSettings wrong = s;
          wrong.tangent_count = k + 2;
          const ErrorChecker misfit(wrong);
          const State x = State::Random(size), dxdt = State::Random(size), err = State::Random(size) * 1e-6;
          State x_h = x.head(n), f_h = dxdt.head(n), e_h = err.head(n), x_t = x.tail(size - n),
                f_t = dxdt.tail(size - n), e_t = err.tail(size - n);
          CHECK(misfit.error(algebra, x, dxdt, err, dt) ==
                std::max(head.error(algebra, x_h, f_h, e_h, dt), tangent.error(algebra, x_t, f_t, e_t, dt)));
        }
      }
    }
  }
}

TEST_CASE("PI step control: the step settles where err = ρ and does not grow after a rejection", "[integrator]") {
  // Oracle: the closed form h_new/h = (ρ/err)^(0.3/q) (err_prev/err)^(0.4/q), q = 5.
  using Catch::Matchers::WithinRel;
  PiStepAdjuster pi(std::numeric_limits<double>::max());
  const int order = 5;
  const double rho = PiStepAdjuster::target;
  CHECK_THAT(pi.increase_step(1.0, rho, order), WithinRel(1.0, 1e-15));  // err_prev = ρ initially
  CHECK_THAT(pi.increase_step(1.0, 0.5 * rho, order), WithinRel(std::pow(2.0, 0.3 / 5 + 0.4 / 5), 1e-14));
  CHECK_THAT(pi.increase_step(1.0, 0.25 * rho, order), WithinRel(std::pow(4.0, 0.3 / 5) * std::pow(2.0, 0.4 / 5), 1e-14));
  double h = 1.0, err = 0.5 * rho;  // a steady error: the step grows until err = ρ, here err ∝ h^5
  for (int k = 0; k < 200; ++k) {
    h = pi.increase_step(h, err, order);
    err = 0.5 * rho * std::pow(h, 5);
  }
  CHECK_THAT(err, WithinRel(rho, 1e-6));
  CHECK(pi.increase_step(1.0, 1e-30, order) == 5.0);  // growth capped at 5x
  PiStepAdjuster after_reject(std::numeric_limits<double>::max());
  CHECK_THAT(after_reject.decrease_step(1.0, 10.0, order - 1), WithinRel(0.9 * std::pow(10.0, -0.2), 1e-14));
  CHECK(after_reject.increase_step(1.0, 1e-3, order) == 1.0);  // first accept after a rejection: no growth
  PiStepAdjuster capped(0.5);
  CHECK(capped.increase_step(1.0, 1e-3, order) == 0.5);
  CHECK(capped.increase_step(-1.0, 1e-3, order) == -0.5);
  CHECK_FALSE(capped.check_step_size_limit(-2.0));  // Odeint then takes get_max_dt(): backwards still
  CHECK(capped.get_max_dt() == -0.5);
}

TEST_CASE("PI step control needs fewer RHS calls than Odeint's where the step is stability-limited",
          "[integrator]") {
  // u'' + 8u' + 160u = cos(εt), ε = 1e-3: eigenvalues −4 ± 12i, those of the full model's
  // stiffest axial mode. After the transient the solution is the slow steady state
  // u = Re[e^{iεt} / (160 − ε² + 8iε)], which accuracy alone would step in seconds, so
  // Dormand-Prince is held at its stability limit (h ≈ 0.26). Oracles: that analytic steady
  // state, and Odeint's default controller on the same problem, which cycles between accepts
  // and rejects there.
  namespace odeint = boost::numeric::odeint;
  struct Forced {
    long* calls;
    void operator()(const State& x, State& dxdt, double t) const {
      ++*calls;
      dxdt[0] = x[1];
      dxdt[1] = std::cos(1e-3 * t) - 160.0 * x[0] - 8.0 * x[1];
    }
  };
  const double t_end = 2000.0;
  const auto steady = [](double t) { return (std::exp(std::complex<double>(0.0, 1e-3 * t)) /
                                             std::complex<double>(160.0 - 1e-6, 8e-3)).real(); };
  struct Count {
    long calls = 0, accepted = 0, rejected = 0;
  };
  const auto run = [&](auto controlled, Count& n) {
    State x = State::Zero(2);
    double t = 0.0, dt = 0.01;
    while (t < t_end) {
      dt = std::min(dt, t_end - t);
      ++(controlled.try_step(Forced{&n.calls}, x, t, dt) == odeint::success ? n.accepted : n.rejected);
    }
    return x[0];
  };
  IntegratorSettings s;
  s.rtol = s.atol = 1e-6;
  Count pi, reference;
  const double pi_end = run(make_controlled<Dopri5>(s), pi);
  const double reference_end =
      run(odeint::controlled_runge_kutta<Dopri5, ErrorChecker>(ErrorChecker(s.atol, s.rtol)), reference);
  INFO("PI: " << pi.accepted << " accepted, " << pi.rejected << " rejected, " << pi.calls << " RHS calls");
  INFO("Odeint's default: " << reference.accepted << " accepted, " << reference.rejected << " rejected, "
                            << reference.calls << " RHS calls");
  // The damped dynamics do not accumulate local errors: both stay within atol/10 of the
  // steady state.
  CHECK_THAT(pi_end, Catch::Matchers::WithinAbs(steady(t_end), 1e-7));
  CHECK_THAT(reference_end, Catch::Matchers::WithinAbs(steady(t_end), 1e-7));
  // Both ride the same stability limit; the PI controller rejects fewer steps on the way.
  // Measured: 2130 of 9977 steps rejected against 2805 of 11083, 0.90x the RHS calls.
  CHECK(pi.rejected < 0.85 * reference.rejected);
  CHECK(pi.calls < 0.95 * reference.calls);
}

TEST_CASE("a restarted DenseIntegrator steps exactly as a new one", "[integrator]") {
  // Oracle: a fresh integrator from the same state. initialize must also reset the step
  // controller's memory (its last error and rejection), which 50 earlier steps have set.
  for (const StepperKind stepper : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134}) {
    IntegratorSettings s;
    s.rtol = s.atol = 1e-8;
    s.stepper = stepper;
    DenseIntegrator<Kepler2D> restarted(Kepler2D{}, s), fresh(Kepler2D{}, s);
    restarted.initialize(kepler_start(), 0.0);
    for (int k = 0; k < 50; ++k) restarted.step();
    restarted.initialize(kepler_start(), 0.0);
    fresh.initialize(kepler_start(), 0.0);
    for (int k = 0; k < 30; ++k) {
      restarted.step();
      fresh.step();
      REQUIRE(restarted.current_time() == fresh.current_time());
      REQUIRE(restarted.current_state() == fresh.current_state());
    }
  }
}

TEST_CASE("RKF78 output times cost half a step each, as cuts at random points of a step should",
          "[integrator]") {
  // Landing on an output time cuts one step short; its small error must not shrink the steps
  // after it. Oracle: the same run with a single output at the end. An output time at a
  // uniformly random point of a step wastes half a step on average (13 RHS calls a step),
  // plus 2% for the slightly different step sequence. Measured: 0.47 steps per output (11 102
  // against 9 971 calls), and 0.88 when the cut step's error was fed to the controller.
  struct Counted {
    long* calls;
    Eigen::Index dimension() const { return 4; }
    void operator()(const State& x, State& dx, double t) const {
      ++*calls;
      Kepler2D{}(x, dx, t);
    }
  };
  IntegratorSettings s;
  s.rtol = s.atol = 1e-10;
  s.stepper = StepperKind::rkf78;
  const double span = 20.0 * kepler_orbit().period();
  const auto calls_with_outputs = [&](double interval) {
    long calls = 0;
    integrate_observed(Counted{&calls}, kepler_start(), 0.0, span, interval, s, [](double, const State&) { return true; });
    return calls;
  };
  const long single = calls_with_outputs(span);
  const double interval = span / 186.3;  // about 4 steps per interval, never commensurate with them
  const long outputs = static_cast<long>(span / interval);
  const long many = calls_with_outputs(interval);
  INFO("RHS calls: " << single << " with one output, " << many << " with " << outputs << " outputs");
  CHECK(many <= 1.02 * single + 0.5 * 13 * outputs);
}
