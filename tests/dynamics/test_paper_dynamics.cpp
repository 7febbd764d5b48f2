// The paper's §4.3 (Figs. 14-16) on the reduced model, paper case: l = 10 km, EA = 5e4 N,
// m_S = 1000 kg, perigee 350 km, θ0 = π/150 at perigee (the paper's Fig. 14 start).
//
// Integration: rtol = atol = 1e-8. Exponents are long-time averages of log growth factors; the
// integration error (≈ 1e-8 relative per step) perturbs them far below their statistical error,
// and the step count is 2.5× smaller than at 1e-10 (dopri5 steps scale as rtol^(-1/5)).
// Renormalisation every 1/20 orbit, as the `tether lyapunov` default.
//
// Error bars on a chaotic orbit. The chaotic sea of this Hamiltonian system is sticky (the
// trajectory lingers near regular islands), so a single 100-orbit run's batch-means error of
// lyapunov.hpp (batches of 2.5 orbits) underestimates the spread of finite-time exponents by
// a factor 3-5 (measured: 8 starts give 0.8..2.5 per orbit with quoted errors ≈ 0.1). The tests
// therefore use an ensemble of 8 starts, θ0 = π/150 + 0.02 k, whose exponents are independent,
// and take the standard error of the ensemble mean as the error of each method.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "../support/paper_model.hpp"
#include "tether/analysis/chaos_indicators.hpp"
#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/poincare.hpp"
#include "tether/constants.hpp"
#include "tether/integrator.hpp"
#include "tether/models/reduced_model.hpp"

using namespace tether;
using namespace tether::analysis;

namespace {

constexpr double theta0 = constants::pi / 150;

using test::paper_model;

IntegratorSettings settings() {
  IntegratorSettings s;
  s.rtol = s.atol = 1e-8;
  return s;
}

struct Mean {
  double value, error;  // mean and standard error of the mean
};
Mean mean_of(const std::vector<double>& v) {
  const double n = static_cast<double>(v.size());
  const double m = std::accumulate(v.begin(), v.end(), 0.0) / n;
  double ss = 0.0;
  for (double x : v) ss += (x - m) * (x - m);
  return {m, std::sqrt(ss / (n - 1) / n)};
}

// Largest exponent per orbit by both methods for an ensemble of starts.
struct Ensemble {
  std::vector<double> spectrum, two_trajectory;
};
Ensemble ensemble(const ReducedModel& m, int members, double orbits) {
  const double T = m.orbital_period();
  Ensemble out;
  for (int k = 0; k < members; ++k) {
    const State x0 = m.initial_state(theta0 + 0.02 * k, 0.0);
    LyapunovOptions o;
    o.count = 1;
    o.transient_time = 10 * T;
    o.total_time = orbits * T;
    o.renormalisation_interval = T / 20;
    const LyapunovResult a = lyapunov_spectrum(m, x0, 0.0, settings(), o);
    TwoTrajectoryOptions o2;
    o2.transient_time = 10 * T;
    o2.total_time = orbits * T;
    o2.renormalisation_interval = T / 20;
    const LyapunovResult b = largest_lyapunov_two_trajectory(m, x0, 0.0, settings(), o2);
    REQUIRE(a.status == Status::ok);
    REQUIRE(b.status == Status::ok);
    out.spectrum.push_back(a.exponents[0] * T);
    out.two_trajectory.push_back(b.exponents[0] * T);
  }
  return out;
}

// Closed-curve statistic of section points (θ, θ̇): each coordinate scaled to unit variance,
// points ordered by their angle about the centroid; returns the ordered perimeter over
// 2π·(rms radius) and, in `max_gap`, the largest successive distance over the rms radius.
// Points on a star-shaped closed curve give ≈ 1 (exactly 1 for a densely sampled circle, 0.95
// for a 3:1 ellipse) and gaps ≈ 2π/N; a two-dimensional cloud gives a zigzag whose perimeter
// grows like N: ratio ≫ 1 and gaps ≈ the cloud's size.
double curve_ratio(const std::vector<double>& a, const std::vector<double>& b, double& max_gap) {
  const std::size_t n = a.size();
  const auto standardise = [n](const std::vector<double>& v) {
    const double m = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(n);
    double ss = 0.0;
    for (double x : v) ss += (x - m) * (x - m);
    const double sd = std::sqrt(ss / static_cast<double>(n));
    std::vector<double> out(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = (v[i] - m) / sd;
    return out;
  };
  const std::vector<double> u = standardise(a), w = standardise(b);
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t i, std::size_t j) { return std::atan2(w[i], u[i]) < std::atan2(w[j], u[j]); });
  double perimeter = 0.0, rms = 0.0;
  max_gap = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k], j = order[(k + 1) % n];
    const double d = std::hypot(u[j] - u[i], w[j] - w[i]);
    perimeter += d;
    max_gap = std::max(max_gap, d);
    rms += u[i] * u[i] + w[i] * w[i];
  }
  rms = std::sqrt(rms / static_cast<double>(n));
  max_gap /= rms;
  return perimeter / (2 * constants::pi * rms);
}

double section_curve_ratio(double e, long samples, double& max_gap) {
  const ReducedModel m = paper_model(e);
  PoincareOptions o;
  o.transient_crossings = 10;
  o.max_crossings = samples;
  const PoincareResult r = poincare_section(m, m.initial_state(theta0, 0.0), 0.0, settings(), o);
  REQUIRE(r.status == Status::ok);
  REQUIRE(static_cast<long>(r.states.size()) == samples);
  std::vector<double> theta, rate;
  for (std::size_t i = 0; i < r.states.size(); ++i) {
    theta.push_back(m.pitch(r.states[i], r.times[i]));
    rate.push_back(m.pitch_rate(r.states[i], r.times[i]));
  }
  return curve_ratio(theta, rate, max_gap);
}

}  // namespace

TEST_CASE("paper e = 0.0218: largest Lyapunov exponent ≈ 0", "[paper][lyapunov]") {
  // "≈ 0" means, for the 400-orbit finite-time exponent λ(t):
  //  (a) |λ| is within 3 of its own error estimates (which, for a regular orbit, is conservative);
  //  (b) the convergence history telescopes: the log growth accumulated over the second half,
  //      λ(t)t − λ(t/2)t/2, is below 3 (a factor e³ ≈ 20 in 200 orbits, i.e. polynomial
  //      growth); an exponent λ would add λ·200 orbits to it, so this bounds λ ≲ 0.015/orbit,
  //      1% of the chaotic value at e = 0.3625 (≈ 1.7/orbit).
  const ReducedModel m = paper_model(0.0218);
  const double T = m.orbital_period();
  LyapunovOptions o;
  o.count = 1;
  o.total_time = 400 * T;
  o.renormalisation_interval = T / 20;
  const LyapunovResult r = lyapunov_spectrum(m, m.initial_state(theta0, 0.0), 0.0, settings(), o);
  REQUIRE(r.status == Status::ok);
  const double lambda = r.exponents[0] * T, error = r.errors[0] * T;  // per orbit
  const Eigen::Index last = r.history.rows() - 1, half = last / 2;
  const double growth_second_half = r.history(last, 0) * r.history_time[last] - r.history(half, 0) * r.history_time[half];
  INFO("λ1 = " << lambda << " ± " << error << " per orbit; log growth over the second half " << growth_second_half
               << "; λ(t/2) = " << r.history(half, 0) * T);
  CHECK(std::abs(lambda) < 3 * error);
  CHECK(growth_second_half < 3.0);
  CHECK(std::abs(lambda) < 0.03);
}

TEST_CASE("paper e = 0.0218: the perigee-section points lie on a closed curve (quasi-periodic)", "[paper][poincare]") {
  double gap = 0.0, gap_chaos = 0.0;
  const double ratio = section_curve_ratio(0.0218, 300, gap);
  // Negative control: the same statistic on the chaotic e = 0.3625 section.
  const double ratio_chaos = section_curve_ratio(0.3625, 300, gap_chaos);
  INFO("perimeter/(2π r_rms): e = 0.0218 " << ratio << " (max gap " << gap << "), e = 0.3625 " << ratio_chaos
                                           << " (max gap " << gap_chaos << ")");
  CHECK(ratio < 1.3);
  CHECK(gap < 0.2);  // ≈ 10× the mean spacing 2π/300 would be a hole; a cloud gives gaps ≈ 1
  CHECK(ratio_chaos > 5.0);
}

TEST_CASE("paper e = 0.3625: chaos, and spectrum and two-trajectory exponents agree", "[paper][lyapunov]") {
  const Ensemble en = ensemble(paper_model(0.3625), 8, 100);
  const Mean a = mean_of(en.spectrum), b = mean_of(en.two_trajectory);
  INFO("λ1 per orbit: spectrum " << a.value << " ± " << a.error << ", two-trajectory " << b.value << " ± " << b.error);
  CHECK(a.value > 6 * a.error);  // clearly positive: many error bars above 0
  CHECK(b.value > 6 * b.error);
  CHECK(*std::min_element(en.spectrum.begin(), en.spectrum.end()) > 0.3);  // every start is chaotic
  CHECK(*std::min_element(en.two_trajectory.begin(), en.two_trajectory.end()) > 0.3);
  CHECK(std::abs(a.value - b.value) < 3 * std::hypot(a.error, b.error));
}

TEST_CASE("paper e = 0.0218 and 0.3625: MEGNO and SALI tell the regular line from the chaotic one",
          "[paper][chaos]") {
  // chaos_indicators.hpp over 100 orbits after 10, three starts θ0 = π/150 + 0.02 k each.
  // Regular motion: ⟨Y⟩ ≤ 2 (it tends to 2 on a torus, to 0 near a stable periodic orbit; it
  // rises from 0 towards those values, so it stays below 2.5) and SALI away from 0. Chaos:
  // ⟨Y⟩ ≈ λ1 t/2 (Cincotta & Simó 2000), so ⟨Y⟩/(t/2) is a second estimate of the same runs'
  // finite-time λ1 = ln|δ|/t. Run by run they differ by ⟨Y⟩'s O(1) offset and its weighting
  // towards late times, which on this sticky orbit depends on when a run lingers near an
  // island: 4-8% in the x86-64-v3 build, but 27.5% for one start in the x86-64 baseline, whose
  // rounding re-samples the trajectories (λ1 1.20 per orbit there against 1.60). So the two
  // are compared in the mean over the three starts (measured 3.4% and 8.8% apart in the two
  // builds), within 25%.
  double megno_rate = 0.0, lyapunov = 0.0;  // Σ ⟨Y⟩/(t/2) and Σ λ1 at e = 0.3625 [1/s]
  for (int k = 0; k < 3; ++k) {
    for (double e : {0.0218, 0.3625}) {
      const ReducedModel m = paper_model(e);
      const double T = m.orbital_period();
      ChaosOptions o;
      o.transient_time = 10 * T;
      o.total_time = 100 * T;
      o.renormalisation_interval = T / 20;
      const ChaosResult r = chaos_indicators(m, m.initial_state(theta0 + 0.02 * k, 0.0), 0.0, settings(), o);
      REQUIRE(r.status == Status::ok);
      INFO("e = " << e << ", start " << k << ": <Y> = " << r.megno << ", SALI = " << r.sali << ", λ1 = " << r.lyapunov * T
                  << " per orbit");
      if (e < 0.1) {
        CHECK(r.megno < 2.5);
        CHECK(r.sali > 1e-3);
      } else {
        CHECK(r.megno > 20.0);
        CHECK(r.sali < 1e-8);
        megno_rate += r.megno / (o.total_time / 2);
        lyapunov += r.lyapunov;
      }
    }
  }
  INFO("over the three chaotic runs: Σ <Y>/(t/2) = " << megno_rate << " 1/s, Σ λ1 = " << lyapunov << " 1/s");
  CHECK(std::abs(megno_rate - lyapunov) < 0.25 * lyapunov);
}

TEST_CASE("tension-only tether: the methods still agree at a chaotic e although the RHS switches",
          "[paper][lyapunov][slack]") {
  // lyapunov.hpp: the tangent flow uses the Jacobian of the active branch (slack: no spring
  // term) and neglects the saltation at the switch. The test first shows that the switch is
  // exercised (S spends a measurable fraction of the time inside l), then that the two
  // methods, the second of which sees the true non-smooth flow, agree.
  const ReducedModel m = paper_model(0.3625, SpringLaw::tension_only);
  const double T = m.orbital_period();
  long slack = 0, samples = 0;
  integrate_observed(m, m.initial_state(theta0, 0.0), 0.0, 50 * T, T / 400, settings(), [&](double t, const State& x) {
    ++samples;
    if (m.tension(x, t) == 0.0) ++slack;
    return true;
  });
  const double slack_fraction = static_cast<double>(slack) / static_cast<double>(samples);
  const Ensemble en = ensemble(m, 8, 100);
  const Mean a = mean_of(en.spectrum), b = mean_of(en.two_trajectory);
  INFO("slack fraction " << slack_fraction << "; λ1 per orbit: spectrum " << a.value << " ± " << a.error
                         << ", two-trajectory " << b.value << " ± " << b.error);
  CHECK(slack_fraction > 1e-3);
  CHECK(a.value > 6 * a.error);
  CHECK(std::abs(a.value - b.value) < 3 * std::hypot(a.error, b.error));
}

TEST_CASE("paper Fig. 14: the transition to chaos lies between e = 0.28 and 0.34", "[paper][bifurcation]") {
  // Indicator: the two-trajectory largest exponent over 100 orbits from the Fig. 14 start.
  // Regular motion gives λ ≈ ln(polynomial growth)/t ≈ 0.05-0.1 per orbit, chaos 1.3-2 per
  // orbit (measured on e = 0.20..0.40); the threshold 0.5 per orbit sits in the wide gap.
  // e_c is bracketed on a 0.01 grid and refined by 4 bisections (width 0.0006).
  const auto chaotic = [](double e) {
    const ReducedModel m = paper_model(e);
    const double T = m.orbital_period();
    TwoTrajectoryOptions o;
    o.total_time = 100 * T;
    o.renormalisation_interval = T / 20;
    const LyapunovResult r = largest_lyapunov_two_trajectory(m, m.initial_state(theta0, 0.0), 0.0, settings(), o);
    REQUIRE(r.status == Status::ok);
    return r.exponents[0] * T > 0.5;
  };
  double lo = 0.28, hi = 0.28;
  REQUIRE_FALSE(chaotic(lo));
  while (hi < 0.34 + 1e-9 && !chaotic(hi + 0.01)) hi += 0.01;
  hi += 0.01;
  lo = hi - 0.01;
  REQUIRE(hi < 0.34 + 1e-9);
  for (int i = 0; i < 4; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chaotic(mid) ? hi : lo) = mid;
  }
  const double e_c = 0.5 * (lo + hi);
  INFO("transition to chaos at e_c = " << e_c << " ± " << 0.5 * (hi - lo) << " (paper: 0.3153)");
  CHECK(e_c > 0.28);
  CHECK(e_c < 0.34);
  CHECK(chaotic(0.34));
}
