// MEGNO, FLI, SALI and the finite-time λ1 (chaos_indicators.hpp) against independent oracles:
// closed-form tangent flows integrated by quadrature, the asymptotic laws of each indicator on
// integrable, periodic and chaotic motion, Lorenz's published λ1, and Skokos' ordered and
// chaotic Hénon–Heiles orbits.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <vector>

#include "../core/kepler_problem.hpp"
#include "tether/analysis/chaos_indicators.hpp"
#include "tether/analysis/test_systems.hpp"

using namespace tether;
using namespace tether::analysis;

namespace {

IntegratorSettings tight() {
  IntegratorSettings s;
  s.rtol = s.atol = 1e-12;
  return s;
}

ChaosOptions over(double total, double interval) {
  ChaosOptions o;
  o.total_time = total;
  o.renormalisation_interval = interval;
  return o;
}

// Y(T) and ⟨Y⟩(T) from the tangent vector's log-length L(t) = ln|δ(t)|, L(0) = 0, by
// integration by parts, Y(t) = 2 L(t) − (2/t) ∫0^t L, then ⟨Y⟩ = (1/T) ∫0^T Y: trapezoidal
// sums on 10^6 intervals, whose error (h² T max|L''|/12 ≈ 1e-9 here) is far below the tests'.
struct MegnoByQuadrature {
  double instant, mean;
};
MegnoByQuadrature megno_by_quadrature(const std::function<double(double)>& log_length, double total) {
  const long intervals = 1'000'000;
  const double h = total / static_cast<double>(intervals);
  double integral_l = 0.0, integral_y = 0.0, l_prev = log_length(0.0), y_prev = 0.0, y = 0.0;
  for (long i = 1; i <= intervals; ++i) {
    const double t = h * static_cast<double>(i);
    const double l = log_length(t);
    integral_l += 0.5 * h * (l + l_prev);
    y = 2.0 * l - 2.0 * integral_l / t;
    integral_y += 0.5 * h * (y + y_prev);
    l_prev = l;
    y_prev = y;
  }
  return {y, integral_y / total};
}

// The indicators' starting tangent vector (the first generic orthonormal column).
Eigen::Vector2d start_vector() { return analysis::detail::generic_orthonormal(2, 2).col(0); }

// 2 (⟨Y⟩(T) − ⟨Y⟩(T/2)) / (T/2): the slope λ1 of chaotic motion, where ⟨Y⟩ ≈ λ1 t/2 + c.
double megno_slope(const ChaosResult& r) {
  const Eigen::Index last = r.history.rows() - 1, half = (last + 1) / 2 - 1;
  return 2.0 * (r.history(last, 1) - r.history(half, 1)) / (r.history_time[last] - r.history_time[half]);
}

}  // namespace

TEST_CASE("chaos indicators: MEGNO equals quadrature of the closed-form tangent flow", "[chaos]") {
  SECTION("a linear saddle: ⟨Y⟩ grows as λ1 t/2, FLI and λ1 follow e^(λ1 t)") {
    LinearSystem saddle;
    saddle.a = Matrix::Zero(2, 2);
    saddle.a(0, 0) = 0.3;
    saddle.a(1, 1) = -0.5;
    const Eigen::Vector2d d = start_vector();
    const double total = 50.0;
    const auto log_length = [&](double t) { return std::log(std::hypot(d[0] * std::exp(0.3 * t), d[1] * std::exp(-0.5 * t))); };
    const MegnoByQuadrature q = megno_by_quadrature(log_length, total);
    // τ = 2.5 makes the tangent vectors grow e^0.75 per block: renormalisation must leave Y intact.
    const ChaosResult r = chaos_indicators(saddle, State::Ones(2), 0.0, tight(), over(total, 2.5));
    REQUIRE(r.status == Status::ok);
    CHECK(r.blocks == 20);
    CHECK(std::abs(r.megno_instant - q.instant) < 1e-7);
    CHECK(std::abs(r.megno - q.mean) < 1e-7);
    CHECK(std::abs(r.megno - 0.3 * total / 2.0) < 1.0);  // the asymptote λ1 t/2 plus an O(1) offset
    CHECK(std::abs(r.fli - log_length(total)) < 1e-9);
    CHECK(std::abs(r.lyapunov - log_length(total) / total) < 1e-10);
    // Both vectors align with the unstable direction: SALI → 0 as e^(−(λ1 − λ2) t) = e^(−0.8 t).
    CHECK(r.sali < 1e-12);
  }
  SECTION("an isochronous oscillator (ω = 2): ⟨Y⟩ → 0, the stable-periodic-orbit value") {
    HarmonicOscillator oscillator;
    oscillator.omega = 2.0;
    const Eigen::Vector2d d = start_vector();
    const auto log_length = [&](double t) {
      const double c = std::cos(2.0 * t), s = std::sin(2.0 * t);
      return std::log(std::hypot(d[0] * c + d[1] * s / 2.0, -2.0 * d[0] * s + d[1] * c));
    };
    const double total = 200.0;
    const MegnoByQuadrature q = megno_by_quadrature(log_length, total);
    const ChaosResult r = chaos_indicators(oscillator, State::Ones(2), 0.0, tight(), over(total, 1.0));
    REQUIRE(r.status == Status::ok);
    CHECK(std::abs(r.megno - q.mean) < 1e-7);
    CHECK(std::abs(r.megno_instant - q.instant) < 1e-7);
    CHECK(std::abs(r.megno) < 0.05);  // |⟨Y⟩| = O(ln t / t): the quadrature gives 0.008 here
  }
}

TEST_CASE("chaos indicators: ⟨Y⟩ → 2 and linear tangent growth on the Kepler problem", "[chaos]") {
  // Kepler's tori are not isochronous (the period depends on the energy), so nearby orbits
  // drift apart linearly: δ = t A(t) + B(t) with A, B periodic. Then FLI = ln t + O(1), Y(t)
  // oscillates about 2 with an O(1) amplitude (ln|A| is periodic), and ⟨Y⟩ → 2 as O(ln t / t).
  // Every orbit is periodic (the tori are degenerate, one shear direction), so both tangent
  // vectors turn towards that direction: SALI ∝ 1/t, where a non-degenerate torus keeps it
  // away from 0 (Skokos et al. 2003, Prog. Theor. Phys. Suppl. 150, 439).
  const double period = 2.0 * M_PI * std::pow(1.0 / (1.0 - 0.3), 1.5);  // μ = 1, a = r_p/(1 − e)
  ChaosOptions o = over(1600.0 * period, period);
  o.history_stride = 400;
  const ChaosResult r = chaos_indicators(testing::Kepler2D{}, testing::kepler_state(0.0), 0.0, tight(), o);
  REQUIRE(r.status == Status::ok);
  REQUIRE(r.history.rows() == 4);  // after 400, 800, 1200 and 1600 orbits
  const double at400 = r.history(0, 1) - 2.0, at1600 = r.history(3, 1) - 2.0;
  CHECK(std::abs(at1600) < 0.01);
  // A deviation ∝ ln(t/t0)/t peaks at t = e t0; the peak seen at about 200 orbits gives
  // t0 = 74 orbits and at1600/at400 = 0.45. A 1/t decay would give 0.25, none 1.
  CHECK(std::abs(at1600 / at400 - 0.45) < 0.1);
  CHECK(std::abs((r.history(3, 2) - r.history(0, 2)) - std::log(4.0)) < 1e-3);  // |δ| ∝ t
  CHECK(std::abs(r.history(3, 3) / r.history(0, 3) - 0.25) < 0.01);            // SALI ∝ 1/t
}

TEST_CASE("chaos indicators: ⟨Y⟩ → 0 on the Van der Pol limit cycle", "[chaos]") {
  // The tangent vector aligns with the flow f(x(t)), which is periodic and bounded, so ln|δ|
  // stays bounded and ⟨Y⟩ = O(1/t) → 0; λ1(t) → 0 as 1/t.
  ChaosOptions o = over(800.0, 1.0);
  o.transient_time = 100.0;  // onto the cycle
  o.history_stride = 200;
  const ChaosResult r = chaos_indicators(VanDerPol{}, State::Constant(2, 0.5), 0.0, tight(), o);
  REQUIRE(r.status == Status::ok);
  const double at200 = r.history(0, 1), at800 = r.history(3, 1);
  CHECK(std::abs(at800) < 0.05);
  CHECK(std::abs(at800) < 0.5 * std::abs(at200));
  CHECK(std::abs(r.lyapunov) < 5e-3);
}

TEST_CASE("chaos indicators: ⟨Y⟩ ≈ λ1 t/2 on Lorenz, λ1 = 0.9056", "[chaos]") {
  ChaosOptions o = over(1000.0, 1.0);
  o.transient_time = 50.0;
  IntegratorSettings s;
  s.rtol = s.atol = 1e-10;
  const ChaosResult r = chaos_indicators(Lorenz{}, State::Ones(3), 0.0, s, o);
  REQUIRE(r.status == Status::ok);
  // Published λ1 = 0.9056 [Sprott 2003]. Over T = 1000 the finite-time exponent's batch-means
  // error (lyapunov_spectrum from this start) is 0.008, so 0.03 is about 4 of them; the slope
  // of ⟨Y⟩ over [T/2, T] averages half as long (error about 0.011): 0.05 is 4.5 of them.
  CHECK(std::abs(r.lyapunov - 0.9056) < 0.03);
  CHECK(std::abs(megno_slope(r) - 0.9056) < 0.05);
  CHECK(r.sali < 1e-12);  // λ1 − λ2 = 0.9: aligned to round-off
}

TEST_CASE("chaos indicators: Skokos' ordered and chaotic Hénon–Heiles orbits at E = 1/8", "[chaos]") {
  const HenonHeiles hh;
  ChaosOptions o = over(2000.0, 1.0);
  o.history_stride = 100;
  SECTION("ordered (y, py) = (0.55, 0): SALI stays away from 0, ⟨Y⟩ → 2") {
    const State x0 = HenonHeiles::on_section(0.125, 0.55, 0.0);
    REQUIRE(std::abs(x0[2] - 0.2417) < 1e-4);  // Skokos' px
    const ChaosResult r = chaos_indicators(hh, x0, 0.0, tight(), o);
    REQUIRE(r.status == Status::ok);
    CHECK(r.history.col(3).minCoeff() > 1e-3);
    CHECK(std::abs(r.megno - 2.0) < 0.1);
    CHECK(std::abs(hh.energy(r.final_state) - 0.125) < 1e-9);
  }
  SECTION("chaotic (y, py) = (−0.016, 0): SALI falls below 1e-8, ⟨Y⟩ grows as λ1 t/2") {
    const State x0 = HenonHeiles::on_section(0.125, -0.016, 0.0);
    REQUIRE(std::abs(x0[2] - 0.49974) < 1e-5);  // Skokos' px
    const ChaosResult r = chaos_indicators(hh, x0, 0.0, tight(), o);
    REQUIRE(r.status == Status::ok);
    CHECK(r.sali < 1e-8);  // Skokos' threshold of chaos
    CHECK(r.megno > 10.0);  // ⟨Y⟩ ≈ λ1 t/2 ≫ 2
    // A second method, the spectrum's QR code on the same finite time. One run cannot be
    // compared: over T = 2000 this sticky orbit's finite-time λ1 scatters by 0.014-0.015
    // between starts 1e-6 apart (40% of its mean), and the mean, 0.035, lies below the
    // long-run 0.052 (the spectrum over 10 T), as the orbit lingers near islands. So over 16
    // such starts the mean of the paired differences must be within three of its standard
    // errors of 0 (measured: −1.4 of them; −0.45 with a fixed atol for the tangent columns).
    LyapunovOptions lo;
    lo.count = 1;
    lo.total_time = o.total_time;
    lo.renormalisation_interval = o.renormalisation_interval;
    const int starts = 16;
    Eigen::ArrayXd difference(starts);
    for (int j = 0; j < starts; ++j) {
      const State start = HenonHeiles::on_section(0.125, -0.016 + 1e-6 * j, 0.0);
      const ChaosResult run = j == 0 ? r : chaos_indicators(hh, start, 0.0, tight(), o);
      const LyapunovResult spectrum = lyapunov_spectrum(hh, start, 0.0, tight(), lo);
      REQUIRE(run.status == Status::ok);
      REQUIRE(spectrum.status == Status::ok);
      difference[j] = run.lyapunov - spectrum.exponents[0];
    }
    const double mean = difference.mean();
    const double standard_error = std::sqrt((difference - mean).square().sum() / (starts - 1) / starts);
    INFO("mean difference " << mean << " ± " << standard_error);
    CHECK(std::abs(mean) < 3.0 * standard_error);
  }
}

TEST_CASE("chaos indicators: the observer hears the trajectory; bad options are refused", "[chaos]") {
  const HarmonicOscillator oscillator;
  ChaosOptions o = over(10.0, 0.75);
  std::vector<double> times;
  double worst_energy = 0.0;
  o.observer = [&](double t, const State& x) {
    times.push_back(t);
    worst_energy = std::max(worst_energy, std::abs(oscillator.energy(x) - 1.0));
  };
  o.transient_time = 1.0;
  const ChaosResult r = chaos_indicators(oscillator, State::Constant(2, 1.0), 0.0, tight(), o);
  REQUIRE(r.status == Status::ok);
  CHECK(r.blocks == 13);  // floor(10 / 0.75)
  REQUIRE(!times.empty());
  CHECK(times.front() > 1.0);
  CHECK(std::is_sorted(times.begin(), times.end()));
  CHECK(times.back() == Approx(1.0 + 13 * 0.75).epsilon(1e-14));
  CHECK(worst_energy < 1e-10);  // E = (1 + 1)/2 = 1 on the observed states: they are x, not δ

  ChaosOptions bad = over(10.0, 0.0);
  const ChaosResult refused = chaos_indicators(oscillator, State::Ones(2), 0.0, tight(), bad);
  CHECK(refused.status == Status::invalid_argument);
  CHECK_THAT(refused.message, Catch::Contains("renormalisation_interval = 0"));
  const ChaosResult wrong_size = chaos_indicators(oscillator, State::Ones(3), 0.0, tight(), over(1.0, 1.0));
  CHECK(wrong_size.status == Status::invalid_argument);
}
