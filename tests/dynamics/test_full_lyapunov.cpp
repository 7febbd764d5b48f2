// Lyapunov exponents of the full n-node model through its exact tangent flow, against
// oracles that do not come from the tangent code: Liouville's formula (the spectrum's sum is
// the time-average of tr J, the phase-space contraction of the tether's damping), the
// finite-time exponent of a regular libration decaying like ln(T)/T, MEGNO's value on it, and,
// where the tether snaps taut (e = 0.3625), central differences of the flow map, the
// two-trajectory exponent and the reduced model's exponent.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "tether/analysis/chaos_indicators.hpp"
#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/lyapunov_ensemble.hpp"
#include "tether/analysis/tangent.hpp"
#include "tether/integrator.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/full_model_forces.hpp"
#include "tether/models/reduced_model.hpp"

using namespace tether;
using namespace tether::analysis;

namespace {

IntegratorSettings settings(double tol) {
  IntegratorSettings s;
  s.rtol = s.atol = tol;
  return s;
}

// (1/T) ∫ tr J dt along the trajectory, trapezoid on samples every `dt`.
double mean_trace(const FullModel& m, const State& x0, double duration, double dt, const IntegratorSettings& s) {
  double sum = 0.0, previous = 0.0;
  long k = 0;
  integrate_observed(m, x0, 0.0, duration, dt, s, [&](double, const State& x) {
    const double trace = Matrix(m.jacobian(x, 0.0)).trace();
    if (k++ > 0) sum += 0.5 * (previous + trace) * dt;
    previous = trace;
    return true;
  });
  return sum / duration;
}

// The paper's e = 0.3625 case at n = 5, started at perigee with θ = 0. The whole tether goes
// slack near t = 3398 s and its six segments snap taut one after another over 3406.3-3406.6 s:
// at each snap the damping term makes the tension jump by EA α_d ℓ̇/ℓ_e.
FullModel snapping_model() {
  Case c;
  c.orbit.eccentricity = 0.3625;
  c.model.nodes = 5;
  return FullModel::from_case(c);
}

// The full model with its switches hidden: the tangent flow without saltation.
struct WithoutSwitches {
  const FullModel* model;
  Eigen::Index dimension() const { return model->dimension(); }
  void operator()(const State& x, State& dxdt, double t) const { (*model)(x, dxdt, t); }
  void transposed_jacobian_product(const State& x, double t, const Eigen::Ref<const Matrix>& vt,
                                   Eigen::Ref<Matrix> jvt) const {
    model->transposed_jacobian_product(x, t, vt, jvt);
  }
};

template <System S>
State flow(const S& system, const State& x, double t_begin, double t_end, const IntegratorSettings& s) {
  DenseIntegrator<S> integrator(system, s);
  integrator.initialize(x, t_begin);
  State y;
  analysis::detail::advance_to(integrator, t_end, y);
  return y;
}

}  // namespace

TEST_CASE("full model: the spectrum's sum equals the time-average of tr J (Liouville)", "[full][lyapunov]") {
  // Ideal model: every segment stays taut, so tr J = −Σ_j (EA α_d/ℓ_e,j)(1/m_{j−1} + 1/m_j), a
  // constant of the damping alone. With drag and heating on, tr J varies along the orbit and
  // its average is taken numerically. Each with the tangent columns at the trajectory's
  // tolerance and at a looser integrator.tangent_tolerance, which must cost fewer steps.
  for (const bool environment : {false, true}) {
    Case c;
    c.initial.pitch_rate = 5e-5;
    c.environment.drag = c.environment.heating = c.environment.j2 = environment;
    const FullModel m = FullModel::from_case(c);
    const State x0 = m.initial_state(0.0, c.initial.pitch_rate);
    LyapunovOptions o;
    o.count = 0;  // all 132 (153 with heating)
    o.total_time = 200.0;
    o.renormalisation_interval = 5.0;  // exp((λ1 − λn) τ) = e^20: the columns stay independent
    double expected = 0.0;
    if (!environment) {
      const FullModel::Parameters& p = m.parameters();
      for (int j = 1; j <= m.segment_count(); ++j)
        expected -= p.axial_stiffness * p.damping / m.natural_length(j) * (1.0 / m.node_mass(j - 1) + 1.0 / m.node_mass(j));
    } else {
      expected = mean_trace(m, x0, o.total_time, 0.5, settings(1e-10));  // tr J varies on the orbit's time scale
    }
    LyapunovResult at_trajectory_tolerance;
    for (const double tangent_tolerance : {0.0, 1e-8}) {
      IntegratorSettings s = settings(1e-10);
      s.tangent_tolerance = tangent_tolerance;
      const LyapunovResult r = lyapunov_spectrum(m, x0, 0.0, s, o);
      REQUIRE(r.status == Status::ok);
      REQUIRE(r.exponents.size() == m.dimension());
      const double sum = r.exponents.sum();
      INFO("environment " << environment << ", tangent tolerance " << tangent_tolerance << ": Σλ = " << sum
                          << " 1/s, ⟨tr J⟩ = " << expected << " 1/s, " << r.work.rhs_calls << " RHS calls");
      // Σ ln R_jj = ln |det Φ| exactly, so the difference is integration error of the tangent
      // flow: at the stability-limited step (h|λ| ≈ 0.8 for the stiffest damped axial modes) the
      // Dormand-Prince amplification factor differs from e^(hλ) by ~1e-4 relative per step.
      // At tangent tolerance 1e-8 the step on those modes is set by that tolerance instead, a
      // local error of ~1e-8 of a unit vector per step, far inside the same bound.
      CHECK(std::abs(sum - expected) <= 1e-3 * std::abs(expected));
      if (tangent_tolerance == 0.0) {
        at_trajectory_tolerance = r;
        continue;
      }
      // The looser tangent tolerance must pay (fewer calls) without moving any exponent by
      // more than its own statistical error (batch means) at the trajectory's tolerance: the
      // criterion by which 1e-8 was chosen (results/BENCHMARKS.md).
      CHECK(r.work.rhs_calls < at_trajectory_tolerance.work.rhs_calls);
      const Eigen::ArrayXd change = (r.exponents - at_trajectory_tolerance.exponents).array().abs();
      INFO("largest change " << change.maxCoeff() << " 1/s; largest change / error "
                             << (change / at_trajectory_tolerance.errors.array()).maxCoeff());
      CHECK((change <= at_trajectory_tolerance.errors.array()).all());
    }
  }
}

TEST_CASE("full model: the finite-time λ1 of the regular free libration decays like ln(T)/T", "[full][lyapunov]") {
  // Fig. 4's libration on a circular orbit is regular: tangent vectors grow polynomially (at
  // most quadratically, through the defective pair of the orbit's along-track drift), so
  // T λ1(T) grows by at most 2 ln 2 per doubling of T, where a chaotic orbit's grows by λ1 T.
  Case c;
  c.initial.pitch_rate = 5e-5;
  const FullModel m = FullModel::from_case(c);
  const double T = m.parameters().orbit.period();
  LyapunovOptions o;
  o.count = 1;
  o.total_time = 16 * T;
  o.renormalisation_interval = T / 20;
  const LyapunovResult r = lyapunov_spectrum(m, m.initial_state(0.0, 5e-5), 0.0, settings(1e-9), o);
  REQUIRE(r.status == Status::ok);
  std::vector<double> growth;  // T λ1(T) at 2, 4, 8, 16 orbits
  for (Eigen::Index i = 0; i < r.history_time.size(); ++i) {
    const double orbits = r.history_time[i] / T;
    for (double mark : {2.0, 4.0, 8.0, 16.0})
      if (std::abs(orbits - mark) < 1e-6) growth.push_back(r.history(i, 0) * r.history_time[i]);
  }
  REQUIRE(growth.size() == 4);
  for (std::size_t i = 0; i + 1 < growth.size(); ++i) {
    INFO("ln growth at " << (2 << i) << " and " << (4 << i) << " orbits: " << growth[i] << ", " << growth[i + 1]);
    CHECK(growth[i + 1] - growth[i] <= 2.0 * std::log(2.0) + 0.2);
  }
  // λ1(T) = (ln growth)/T: from 2 to 16 orbits a decay like ln(T)/T divides it by ~4-5, where a
  // positive exponent would hold it (→ 1 as the transient fades).
  const double ratio = (growth[3] / 16.0) / (growth[0] / 2.0);
  INFO("λ1 per orbit after 2 and 16 orbits: " << growth[0] / 2.0 << ", " << growth[3] / 16.0);
  CHECK(ratio < 0.35);
}

TEST_CASE("full model: MEGNO of the regular free libration tends to 2", "[full][chaos]") {
  // Fig. 4's libration through the exact tangent (chaos_indicators.hpp): the tangent vectors
  // grow linearly (the finite-time λ1 test above), so Y → 2 and ⟨Y⟩ → 2 (Cincotta & Simó 2000),
  // where quadratic growth would give 4 and chaos λ1 t/2. Over 8 orbits ⟨Y⟩ has climbed from 0
  // to within 0.1 of 2 (measured 2.10); 0.3 keeps it clear of 0 and of 4.
  Case c;
  c.initial.pitch_rate = 5e-5;
  const FullModel m = FullModel::from_case(c);
  const double T = m.parameters().orbit.period();
  ChaosOptions o;
  o.total_time = 8 * T;
  o.renormalisation_interval = T / 20;
  const ChaosResult r = chaos_indicators(m, m.initial_state(0.0, 5e-5), 0.0, settings(1e-9), o);
  REQUIRE(r.status == Status::ok);
  INFO("<Y> = " << r.megno << ", Y = " << r.megno_instant << ", SALI = " << r.sali);
  CHECK(std::abs(r.megno - 2.0) < 0.3);
  CHECK(std::abs(r.megno_instant - 2.0) < 0.3);
}

TEST_CASE("full model: the tangent flow keeps Qᵀ, and its views read the same vectors", "[full][lyapunov]") {
  // Oracle: the column layout's definition, Q' = J Q, computed by the column product.
  Case c;
  const FullModel m = FullModel::from_case(c);
  const Eigen::Index n = m.dimension();
  for (const Eigen::Index k : {2, 20}) {
    const TangentSystem<FullModel> tangent(m, k);
    static_assert(TangentSystem<FullModel>::transposed);
    const State x = m.initial_state(0.01, 1e-4);
    const Matrix q = Matrix::Random(n, k);
    State y = tangent.pack(x, q);
    CHECK(tangent.tangent_part(y) == q);
    CHECK(tangent.state_part(y) == x);
    for (Eigen::Index c2 = 0; c2 < k; ++c2) CHECK(State(tangent.vector(y.data(), c2)) == q.col(c2));
    State dydt;
    tangent(y, dydt, 0.0);
    Matrix jq(n, k);
    m.jacobian_product(x, 0.0, q, jq);
    CHECK(tangent.tangent_part(dydt) == jq);
    tangent.set_tangent_part(y, 2.0 * q);
    CHECK(tangent.tangent_part(y) == 2.0 * q);
  }
}

TEST_CASE("full model: across snaps the tangent flow with saltation is the flow map's derivative", "[full][lyapunov]") {
  // Oracle: central differences of two trajectories, φ(x ± h v), each integrated on its own
  // (no event location: the step-size control resolves the jumps). Over [3400, 3420] s, six
  // snaps. The differences' own error (integration noise / h, and the nonlinearity at the
  // snaps) shows in how they move with h: against the saltation tangent they are off by
  // 3.0-5.8e-4 at h = 1e-4 and 1.7-2.8e-4 at h = 1e-5, so about 3e-4; the bound is three times
  // that. Without saltation the tangent is off by 4.7-9.6e-3, 17-58 times more.
  const FullModel m = snapping_model();
  const IntegratorSettings s = settings(1e-12);
  const double t_begin = 3400.0, t_end = 3420.0, h = 1e-5;
  const State x = flow(m, m.initial_state(0.0, 0.0), 0.0, t_begin, s);
  const Eigen::Index n = m.dimension(), k = 3;
  const Matrix v = analysis::detail::generic_orthonormal(n, k);

  // The window holds snaps: segments that become taut.
  int snaps = 0;
  {
    DenseIntegrator<FullModel> scan(m, s);
    scan.initialize(x, t_begin);
    std::vector<forces::Switch> before = m.switches(x);
    while (scan.current_time() < t_end) {
      scan.step();
      const std::vector<forces::Switch> after = m.switches(scan.current_state());
      for (std::size_t i = 0; i < after.size(); ++i)
        if (after[i].kind == forces::Switch::Kind::slack && before[i].value <= 0.0 && after[i].value > 0.0) ++snaps;
      before = after;
    }
  }
  REQUIRE(snaps >= 6);

  const TangentSystem<FullModel> tangent(m, k);
  const Matrix q = tangent.tangent_part(flow(tangent, tangent.pack(x, v), t_begin, t_end, tangent_settings(s, tangent)));
  const WithoutSwitches hidden{&m};
  const TangentSystem<WithoutSwitches> plain(hidden, k);
  const Matrix q_plain = plain.tangent_part(flow(plain, plain.pack(x, v), t_begin, t_end, tangent_settings(s, plain)));
  for (Eigen::Index j = 0; j < k; ++j) {
    const State plus = x + h * v.col(j), minus = x - h * v.col(j);
    const State difference = (flow(m, plus, t_begin, t_end, s) - flow(m, minus, t_begin, t_end, s)) / (2.0 * h);
    const double error = (q.col(j) - difference).norm() / difference.norm();
    const double error_plain = (q_plain.col(j) - difference).norm() / difference.norm();
    INFO("direction " << j << ": relative error " << error << " with saltation, " << error_plain << " without");
    CHECK(error < 1e-3);
    CHECK(error_plain > 5.0 * error);
  }
}

TEST_CASE("full model at e = 0.3625: λ1 by the tangent flow agrees with two trajectories", "[full][lyapunov]") {
  // Second method: two trajectories d0 = 1e-6 apart (state units), which see the true
  // non-smooth flow. Measured over 1 + 10 orbits: by the tangent flow 6.72e-3 ± 1.16e-3 1/s at
  // 1e-10 (7.04e-3 at 1e-8, 5.45e-3 at 1e-9), by two trajectories 6.30e-3 ± 0.39e-3 at 1e-10
  // (at 1e-9: 2.9e-3 at d0 = 1e-2, 4.8e-3 at 1e-4: larger separations leave the linear regime
  // at the snaps). Without saltation the tangent flow gave 1.0e-3 at 1e-8, five standard
  // errors off. The bound is three standard errors of the difference (batch means,
  // lyapunov.hpp). At 1e-10 the tangent vectors grow to 1e9 between renormalisations: against
  // a fixed atol this run stalled at t = 8.2-10.2e4 s on steps below the spacing of doubles
  // (the error measure per column, integrator.hpp, is what lets it through). 9.7 s of test.
  const FullModel m = snapping_model();
  const double T = m.parameters().orbit.period();
  const State x0 = m.initial_state(0.0, 0.0);
  LyapunovOptions o;
  o.count = 1;
  o.transient_time = T;
  o.total_time = 10.0 * T;
  o.renormalisation_interval = T / 20.0;
  const LyapunovResult tangent = lyapunov_spectrum(m, x0, 0.0, settings(1e-10), o);
  TwoTrajectoryOptions p;
  p.transient_time = o.transient_time;
  p.total_time = o.total_time;
  p.renormalisation_interval = o.renormalisation_interval;
  p.absolute_separation = 1e-6;
  const LyapunovResult pair = largest_lyapunov_two_trajectory(m, x0, 0.0, settings(1e-10), p);
  INFO(tangent.message << " / " << pair.message);
  REQUIRE(tangent.status == Status::ok);
  REQUIRE(pair.status == Status::ok);
  INFO("tangent " << tangent.exponents[0] << " ± " << tangent.errors[0] << ", two trajectories " << pair.exponents[0]
                  << " ± " << pair.errors[0]);
  const double spread = std::hypot(tangent.errors[0], pair.errors[0]);
  CHECK(tangent.exponents[0] - 3.0 * tangent.errors[0] > 0.0);
  CHECK(std::abs(tangent.exponents[0] - pair.exponents[0]) < 3.0 * spread);
}

namespace {

// λ1 from the 8 starts of `tether lyapunov --analysis.ensemble=8` (radius 1e-4 around θ = θ̇ =
// 0), each over 10 orbits after one, renormalised every T/20, at rtol = atol = 1e-8.
template <class Model>
EnsembleSummary lambda1_ensemble(const Model& m, double T) {
  LyapunovOptions o;
  o.count = 1;
  o.transient_time = T;
  o.total_time = 10.0 * T;
  o.renormalisation_interval = T / 20.0;
  std::vector<LyapunovResult> runs;
  for (const LibrationStart& s : ensemble_starts(8, {0.0, 0.0}, 1e-4, 2.0 * std::numbers::pi / T))
    runs.push_back(lyapunov_spectrum(m, m.initial_state(s.pitch, s.pitch_rate), 0.0, settings(1e-8), o));
  return summarise_ensemble(runs);
}

}  // namespace

TEST_CASE("full model at e = 0.3625, n = 20: λ1 is positive and of the reduced model's order",
          "[full][lyapunov][slow]") {
  // Both models under one protocol. "Of the order" is read as within a factor of 10 of the
  // reduced model's mean. Measured: full 1.02e-3 ± 0.25e-3 1/s (three starts at 1.6-2.0e-4,
  // where the tether stays taut, five at 1.4-1.75e-3, where segments go slack and snap),
  // reduced 2.27e-4 ± 0.10e-4: 4.5×. At n = 5 one start gives 40-47× and would fail, which is
  // the discretisation's own slack-snap instability (README, "Switches: saltation"). Every
  // full-model start must be positive, rather than the mean by standard errors: the two groups
  // make the mean's error depend on how the starts split between them, while the factor-10
  // bounds hold for any split (all low: about 1.8e-4; all high: about 1.6e-3). About 4 min of
  // one core, hence [slow].
  Case c;
  c.orbit.eccentricity = 0.3625;
  const FullModel full = FullModel::from_case(c);
  const ReducedModel reduced = ReducedModel::from_case(c);
  const EnsembleSummary f = lambda1_ensemble(full, full.parameters().orbit.period());
  const EnsembleSummary r = lambda1_ensemble(reduced, reduced.orbital_period());
  REQUIRE(f.used == 8);
  REQUIRE(r.used == 8);
  INFO("full " << f.mean[0] << " ± " << f.standard_error[0] << " (min " << f.min[0] << ", max " << f.max[0]
               << "), reduced " << r.mean[0] << " ± " << r.standard_error[0]);
  CHECK(f.min[0] > 0.0);
  CHECK(r.mean[0] - 3.0 * r.standard_error[0] > 0.0);
  CHECK(f.mean[0] > 0.1 * r.mean[0]);
  CHECK(f.mean[0] < 10.0 * r.mean[0]);
}
