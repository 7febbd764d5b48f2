// The stability limit of the explicit steppers (integrator.hpp, stability_step_limit): their
// stability polynomials against the published ones and the order conditions, the bound
// against fixed steps that decay or grow, and the capped step on a stiff damped mode.
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <limits>

#include "tether/analysis/chaos_indicators.hpp"
#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/tangent.hpp"
#include "tether/integrator.hpp"
#include "tether/models/full_model.hpp"
#include "tether/settings.hpp"

using namespace tether;

namespace {

double factorial(int k) { return std::tgamma(k + 1.0); }

// u'' + 8u' + 160u = cos(εt) + F e^(−t/τ) cos(2t), ε = 1e-3: the eigenvalues −4 ± 12i of the
// full model's stiffest axial mode at n = 20 (results/BENCHMARKS.md), declared as its reference
// spectrum. After the transient the solution is the slow steady state
// u = Re[e^{iεt} / (160 − ε² + 8iε)] (plus, with F > 0, the fading response to the fast term),
// which accuracy alone would step in seconds: the step is held by stability.
struct StiffMode {
  long* calls;
  double forcing = 1.0;
  double fast_forcing = 0.0, fast_decay_time = 200.0;  // F [1/s²], τ [s]
  Eigen::VectorXcd spectrum = (Eigen::VectorXcd(2) << std::complex<double>(-4.0, 12.0),
                               std::complex<double>(-4.0, -12.0)).finished();
  void operator()(const State& x, State& dxdt, double t) const {
    ++*calls;
    dxdt[0] = x[1];
    dxdt[1] = forcing * std::cos(1e-3 * t) - 160.0 * x[0] - 8.0 * x[1];
    if (fast_forcing != 0.0) dxdt[1] += fast_forcing * std::exp(-t / fast_decay_time) * std::cos(2.0 * t);
  }
  Eigen::Index dimension() const { return 2; }
  const Eigen::VectorXcd& reference_spectrum() const { return spectrum; }
};
static_assert(HasReferenceSpectrum<StiffMode>);
// The same mode without a declared spectrum: no stepper's step is capped on it.
struct UndeclaredMode {
  StiffMode mode;
  void operator()(const State& x, State& dxdt, double t) const { mode(x, dxdt, t); }
  Eigen::Index dimension() const { return 2; }
};
static_assert(!HasReferenceSpectrum<UndeclaredMode>);
// The wrappers the analyses integrate the full model through keep its spectrum, and so the cap.
static_assert(HasReferenceSpectrum<analysis::TangentSystem<FullModel>> &&
              HasReferenceSpectrum<analysis::detail::PairSystem<FullModel>> &&
              HasReferenceSpectrum<analysis::detail::MegnoSystem<FullModel>>);

// The mode's energy norm, sqrt(u'² + 160 u²), after `steps` fixed steps h of the unforced
// mode from (1, 0), relative to the start.
double growth(StepperKind kind, double h, int steps) {
  long calls = 0;
  const StiffMode mode{&calls, 0.0};
  IntegratorSettings s;
  s.stepper = kind;
  s.rtol = 1e-2;
  s.atol = 1e10;  // every trial accepted: the steps are max_step = h from the first one on
  s.initial_step = s.max_step = h;
  s.stability_limit = false;
  State x0(2);
  x0 << 1.0, 0.0;
  const State x = integrate_observed(mode, x0, 0.0, steps * h, steps * h, s, [](double, const State&) { return true; });
  const auto energy = [](const State& y) { return std::hypot(y[1], std::sqrt(160.0) * y[0]); };
  return energy(x) / energy(x0);
}

}  // namespace

TEST_CASE("the stability polynomials measured on the steppers are theirs", "[integrator][stability]") {
  // dopri5: R(z) = Σ_{k<=5} z^k/k! + z^6/600 (Hairer, Nørsett & Wanner, Solving ODEs I,
  // §II.5, and Hairer & Wanner II, §IV.2). dop853, lsrk134 and rkf78: an order-p method has
  // c_k = 1/k! for k <= p, and R's degree is at most its number of stages (12, 13 and 13).
  // lsrk134 beyond its order: R(z) = 1 + z bᵀ(I − zA)⁻¹ 1, so c_k = bᵀ A^(k−1) 1 on the
  // tableau its 2N coefficients define (lsrk134.hpp), a second route to the same polynomial.
  const StabilityPolynomial& d5 = stability_polynomial(StepperKind::dopri5);
  for (int k = 0; k <= 5; ++k) CHECK_THAT(d5[k], Catch::Matchers::WithinRel(1.0 / factorial(k), 1e-12));
  CHECK_THAT(d5[6], Catch::Matchers::WithinRel(1.0 / 600.0, 1e-12));
  for (int k = 7; k < 16; ++k) CHECK(std::abs(d5[k]) < 1e-14 / std::pow(4.0, k) * 1e3);
  for (const auto& [kind, order, stages] :
       {std::tuple{StepperKind::dop853, 8, 12}, {StepperKind::lsrk134, 4, 13}, {StepperKind::rkf78, 8, 13}}) {
    const StabilityPolynomial& c = stability_polynomial(kind);
    INFO(to_string(kind));
    for (int k = 0; k <= order; ++k) CHECK_THAT(c[k], Catch::Matchers::WithinRel(1.0 / factorial(k), 1e-10));
    CHECK(std::abs(c[order + 1] - 1.0 / factorial(order + 1)) > 1e-3 / factorial(order + 1));  // order is exactly p
    for (int k = stages + 1; k < 16; ++k) CHECK(std::abs(c[k]) < 1e-14 / std::pow(4.0, k) * 1e3);
  }
  const Lsrk134Tableau& t = Lsrk134Tableau::get();
  Eigen::VectorXd power = Eigen::VectorXd::Ones(13);  // A^(k−1) 1
  const StabilityPolynomial& ls = stability_polynomial(StepperKind::lsrk134);
  for (int k = 1; k <= 13; ++k, power = t.a * power) {
    INFO("lsrk134, k = " << k);
    CHECK_THAT(ls[k], Catch::Matchers::WithinAbs(t.b.dot(power), 1e-14 * std::pow(0.25, k) * 1e3));
  }
  CHECK_THROWS_AS(stability_polynomial(StepperKind::rodas), std::invalid_argument);
}

TEST_CASE("the stability bound separates decaying from growing fixed steps", "[integrator][stability]") {
  // Oracle: the steppers themselves, 4000 fixed steps of the unforced mode, 0.1% either side
  // of the bound. |R| moves by 0.6-1.6% there (dopri5 to lsrk134; 6-18% for 1%), so 4000 steps
  // decide by a factor of at least e^24 against the energy norm's factor of 12.6 at most.
  long unused = 0;
  const StiffMode mode{&unused};
  for (const StepperKind kind : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134, StepperKind::rkf78}) {
    const double bound = stability_step_limit(kind, mode.spectrum);
    INFO(to_string(kind) << ": bound " << bound << " s");
    CHECK(growth(kind, 0.999 * bound, 4000) < 1.0);
    CHECK(growth(kind, 1.001 * bound, 4000) > 1.0);
  }
  // No damped mode, or an L-stable method: no bound.
  const Eigen::VectorXcd undamped = (Eigen::VectorXcd(2) << std::complex<double>(0.0, 12.0), 0.5).finished();
  CHECK(std::isinf(stability_step_limit(StepperKind::dopri5, undamped)));
  CHECK(std::isinf(stability_step_limit(StepperKind::rodas, mode.spectrum)));
}

TEST_CASE("the stability limit removes the rejected trials of a stability-held step", "[integrator][stability]") {
  // The forced mode over 2000 s at 1e-6, once with the limit and once without. With it: the
  // steady state within atol/10 (the damped dynamics do not accumulate local errors), only the
  // start's rejections (the step grows from initial_step through the transient: 4 of dopri5's
  // 8240), and fewer RHS calls. Without it the steady state only within atol: riding the bound,
  // the controller lets the stiff mode grow to its tolerance before it cuts the step (dop853:
  // 2.3e-7 off).
  const double t_end = 2000.0;
  const double steady = (std::exp(std::complex<double>(0.0, 1e-3 * t_end)) / std::complex<double>(160.0 - 1e-6, 8e-3)).real();
  for (const StepperKind kind : {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134, StepperKind::rkf78}) {
    WorkCounters work[2];
    double end[2];
    for (const bool limited : {false, true}) {
      long calls = 0;
      IntegratorSettings s;
      s.stepper = kind;
      s.rtol = s.atol = 1e-6;
      s.stability_limit = limited;
      const State x = integrate_observed(StiffMode{&calls}, State::Zero(2), 0.0, t_end, t_end, s,
                                         [](double, const State&) { return true; }, &work[limited]);
      end[limited] = x[0];
    }
    INFO(to_string(kind) << ": without the limit " << to_string(work[0]) << ", u(t_end) " << end[0] << "; with it "
                         << to_string(work[1]) << ", u(t_end) " << end[1] << "; steady " << steady);
    CHECK_THAT(end[0], Catch::Matchers::WithinAbs(steady, 1e-6));
    CHECK_THAT(end[1], Catch::Matchers::WithinAbs(steady, 1e-7));
    CHECK(work[0].rejected_steps > 0.1 * work[0].accepted_steps);
    CHECK(work[1].rejected_steps < 1e-3 * work[1].accepted_steps);
    CHECK(work[1].rhs_calls < work[0].rhs_calls);
  }
}

TEST_CASE("the full model's stiff axial mode caps dopri5's step, and the rejections go", "[integrator][stability]") {
  // Oracle for the spectrum: a Kelvin-Voigt mode (stiffness k, damping α_d k) has
  // λ² + α_d ω² λ + ω² = 0, so Re λ = −(α_d/2)|λ|² for each underdamped axial mode; gravity
  // gradients perturb ω² = 160 /s² by ~n² = 1e-6 /s². Then one orbit at the Fig. 14 case's
  // 1e-5 with the limit and without: no rejection past the start with it, against about one
  // per four accepted steps, and the same motion (S's offset from M within 10 atol: the tether's
  // damped dynamics do not accumulate the local errors, measured 8e-8 m).
  Case c;
  set_case_value(c, "model.type", "full");
  set_case_value(c, "orbit.eccentricity", "0.2");
  const FullModel model = FullModel::from_case(c);
  const Eigen::VectorXcd& spectrum = model.reference_spectrum();
  Eigen::Index stiffest = 0;
  spectrum.cwiseAbs().maxCoeff(&stiffest);
  const std::complex<double> lambda = spectrum[stiffest];
  INFO("stiffest mode " << lambda);
  CHECK_THAT(lambda.real() / std::norm(lambda), Catch::Matchers::WithinRel(-model.parameters().damping / 2, 1e-4));
  IntegratorSettings s = integrator_settings(c);
  s.rtol = s.atol = 1e-5;
  CHECK(stability_limited(model, s).max_step == stability_margin * stability_step_limit(StepperKind::dopri5, spectrum));
  CHECK(stability_limited(model, s).max_step < 0.26);
  WorkCounters work[2];
  State end[2];
  const State x0 = model.initial_state(0.020943951023931952, 0.0);
  const double orbit = model.parameters().orbit.period();
  for (const bool limited : {false, true}) {
    s.stability_limit = limited;
    end[limited] = integrate_observed(model, x0, 0.0, orbit, orbit, s, [](double, const State&) { return true; },
                                      &work[limited]);
  }
  INFO("without the limit " << to_string(work[0]) << "; with it " << to_string(work[1]));
  CHECK(work[0].rejected_steps > 0.15 * work[0].accepted_steps);
  CHECK(work[1].rejected_steps < 1e-3 * work[1].accepted_steps);
  const int s_node = model.node_count() - 1;
  const double offset = (end[1].segment<3>(model.position_index(s_node)) - end[0].segment<3>(model.position_index(s_node))).norm();
  INFO("S's offset from M differs by " << offset << " m");
  CHECK(offset < 10 * s.atol);
}

namespace {
// The forced mode's solution once the homogeneous transient (e^(−4t)) has gone: the slow
// steady state plus the response to the fading fast term, Re[F e^(σt) / (160 + 8σ + σ²)],
// σ = −1/τ + 2i.
double forced_response(const StiffMode& m, double t) {
  const std::complex<double> i(0.0, 1.0), sigma(-1.0 / m.fast_decay_time, 2.0);
  return (m.forcing * std::exp(1e-3 * i * t) / (160.0 - 1e-6 + 8e-3 * i)).real() +
         (m.fast_forcing * std::exp(sigma * t) / (160.0 + 8.0 * sigma + sigma * sigma)).real();
}

struct HandoverRun {
  WorkCounters work;
  long calls = 0;           // counted by the system itself
  double end = 0.0;         // u(t_end)
  double dense_error = 0.0; // max |u − forced_response| over the samples from t = 10 s on
};

// The mode from rest over [0, t_end], sampled every 10 s through the dense output.
HandoverRun run_mode(IntegratorSettings s, double fast_forcing, double t_end, double max_step = 0.0) {
  HandoverRun r;
  StiffMode mode{&r.calls};
  mode.fast_forcing = fast_forcing;
  s.rtol = s.atol = 1e-6;
  s.max_step = max_step;
  const State x = integrate_observed(mode, State::Zero(2), 0.0, t_end, 10.0, s, [&](double t, const State& y) {
    if (t >= 10.0) r.dense_error = std::max(r.dense_error, std::abs(y[0] - forced_response(mode, t)));
    return true;
  }, &r.work);
  r.end = x[0];
  return r;
}

IntegratorSettings stepper(StepperKind kind, bool handover) {
  IntegratorSettings s;
  s.stepper = kind;
  s.handover = handover;
  return s;
}
}  // namespace

TEST_CASE("handover: lsrk134 keeps the stability-held steps and gives dopri5 the accuracy-held ones",
          "[integrator][stability][handover]") {
  // The mode over 5000 s at 1e-6 with a fast forcing (F = 1, τ = 200 s) that holds the step by
  // accuracy below dopri5's cap for the first ~1000 s, then the slow steady state that holds it
  // by stability. Oracles: lsrk134 costs 13 RHS calls an accepted step and dopri5 6, so each
  // regime's cheaper stepper is known; with the handover the run costs less than either
  // stepper alone. The analytic solution: u(t_end) within atol/10 as the limited runs above
  // (the fast term's response has decayed to e^(−25) of its 6e-3), and every 10 s sample of the
  // dense output, across the handovers, no farther from it than the coarser of the two
  // steppers' own interpolants alone (lsrk134's cubic Hermite: measured 2.6e-6; dopri5's
  // 1.0e-7; the handover's 1.4e-6).
  const double t_end = 5000.0;
  const auto lsrk134 = run_mode(stepper(StepperKind::lsrk134, false), 1.0, t_end);
  const auto dopri5 = run_mode(stepper(StepperKind::dopri5, false), 1.0, t_end);
  const auto both = run_mode(stepper(StepperKind::lsrk134, true), 1.0, t_end);
  INFO("lsrk134 " << to_string(lsrk134.work) << "; dopri5 " << to_string(dopri5.work) << "; handover "
                  << to_string(both.work) << "; dense output error " << both.dense_error << " (lsrk134 alone "
                  << lsrk134.dense_error << ", dopri5 alone " << dopri5.dense_error << ")");
  CHECK(both.work.rhs_calls == both.calls);  // every call counted once across the handovers
  CHECK(both.work.rhs_calls < lsrk134.work.rhs_calls);
  CHECK(both.work.rhs_calls < dopri5.work.rhs_calls);
  // Handed over both ways: the calls a step lie between dopri5's 6 (plus its rejections,
  // 3% of its steps here) and lsrk134's 13; one way only would give about 6 or 13 (measured:
  // 8.6). 7 and 12 leave room for the handovers' fresh starts and the rejected trials.
  CHECK(both.work.rhs_calls < 12 * both.work.accepted_steps);
  CHECK(both.work.rhs_calls > 7 * both.work.accepted_steps);
  CHECK_THAT(both.end, Catch::Matchers::WithinAbs(forced_response(StiffMode{nullptr, 1.0, 1.0}, t_end), 1e-7));
  CHECK(both.dense_error <= std::max(lsrk134.dense_error, dopri5.dense_error));
  // Held by stability from the start (F = 0): lsrk134 throughout but for the first few steps,
  // which grow from initial_step below dopri5's cap, a round trip of a few dozen calls (measured:
  // 240 fewer than lsrk134 alone, dopri5's steps being the cheaper ones there). A bound of ten
  // lsrk134 steps above lsrk134 alone: a handover back and forth every 100 s would cost thousands.
  const auto slow = run_mode(stepper(StepperKind::lsrk134, false), 0.0, t_end);
  const auto slow_both = run_mode(stepper(StepperKind::lsrk134, true), 0.0, t_end);
  INFO("slow: lsrk134 " << to_string(slow.work) << ", dense output error " << slow.dense_error << "; handover "
                         << to_string(slow_both.work) << ", " << slow_both.dense_error);
  CHECK(slow_both.work.rhs_calls < slow.work.rhs_calls + 130);
  CHECK(slow_both.dense_error < 1.1 * slow.dense_error);  // lsrk134's interpolant on the same capped steps
}

TEST_CASE("handover is dopri5's run where lsrk134 cannot pay: no spectrum, no cap, a low max_step",
          "[integrator][stability][handover]") {
  // dopri5 without a cap never sits at it (a system that declares no spectrum, or the limit
  // off); with max_step = 0.3 s lsrk134 may not step the 13/6 × 0.243 = 0.53 s where it would
  // pay. Each is dopri5's run after lsrk134's first step: dopri5's calls alone within that
  // step's 13 and the fresh start's 1 (and the rejections their different first steps cause,
  // a few more: 2% of the calls is the bound).
  long calls = 0;
  const UndeclaredMode plain{StiffMode{&calls}};
  const auto ignore = [](double, const State&) { return true; };
  const auto rhs_calls = [&](const auto& system, IntegratorSettings s, double max_step) {
    s.rtol = s.atol = 1e-6;
    s.max_step = max_step;
    WorkCounters w;
    integrate_observed(system, State::Zero(2), 0.0, 200.0, 10.0, s, ignore, &w);
    return w.rhs_calls;
  };
  IntegratorSettings off = stepper(StepperKind::lsrk134, true), dopri5_off = stepper(StepperKind::dopri5, false);
  off.stability_limit = dopri5_off.stability_limit = false;
  const StiffMode mode{&calls};
  for (const auto& [what, with, alone] :
       {std::tuple{"no spectrum", rhs_calls(plain, stepper(StepperKind::lsrk134, true), 0.0),
                   rhs_calls(plain, stepper(StepperKind::dopri5, false), 0.0)},
        {"stability_limit off", rhs_calls(mode, off, 0.0), rhs_calls(mode, dopri5_off, 0.0)},
        {"max_step 0.3 s", rhs_calls(mode, stepper(StepperKind::lsrk134, true), 0.3),
         rhs_calls(mode, stepper(StepperKind::dopri5, false), 0.3)}}) {
    INFO(what << ": handover " << with << " RHS calls, dopri5 alone " << alone);
    CHECK(std::abs(with - alone) < 0.02 * alone);
  }
}

TEST_CASE("handover: a restart goes on with the stepper in use; other steppers ignore the key",
          "[integrator][stability][handover]") {
  // In the fast forcing's accuracy-held phase the run is dopri5's; a restart there (as every
  // Lyapunov block does) keeps dopri5: its next step costs 1 + 6 calls (a fresh start, FSAL),
  // lsrk134's would cost 1 + 12 + 1.
  long calls = 0;
  StiffMode mode{&calls};
  mode.fast_forcing = 1.0;
  IntegratorSettings s = stepper(StepperKind::lsrk134, true);
  s.rtol = s.atol = 1e-6;
  DenseIntegrator<StiffMode> integrator(mode, s);
  integrator.initialize(State::Zero(2), 0.0);
  while (integrator.current_time() < 100.0) integrator.step();
  const State x = integrator.current_state();
  integrator.restart(x, integrator.current_time());
  const long before = calls;
  integrator.step();
  INFO("the step after the restart: " << calls - before << " RHS calls");
  CHECK(calls - before < 13);
  // dopri5 and dop853 have no lsrk134 steps to hand over: the same steps with the key as without.
  for (const StepperKind kind : {StepperKind::dopri5, StepperKind::dop853}) {
    const auto with = run_mode(stepper(kind, true), 1.0, 500.0), without = run_mode(stepper(kind, false), 1.0, 500.0);
    INFO(to_string(kind));
    CHECK(with.work.rhs_calls == without.work.rhs_calls);
    CHECK(with.end == without.end);
  }
}
