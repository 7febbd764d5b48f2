// Lyapunov exponents: spectrum by QR of the variational equations, and the two-trajectory
// largest exponent, against published values, the trace invariant and linear systems.
#include <catch2/catch.hpp>

#include <Eigen/Core>

#include <cmath>

#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/test_systems.hpp"

using namespace tether;
using namespace tether::analysis;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

IntegratorSettings lyapunov_settings() {
  IntegratorSettings s;
  s.rtol = 1e-9;
  s.atol = 1e-9;
  return s;
}

const State lorenz_x0 = (State(3) << 1.0, 1.0, 20.0).finished();

LyapunovOptions lorenz_options() {
  LyapunovOptions o;
  o.transient_time = 100.0;  // onto the attractor
  o.total_time = 20000.0;
  o.renormalisation_interval = 0.5;
  return o;
}

// Lorenz spectrum shared by several test cases (computed once).
const LyapunovResult& lorenz_spectrum() {
  static const LyapunovResult r = lyapunov_spectrum(Lorenz{}, lorenz_x0, 0.0, lyapunov_settings(), lorenz_options());
  return r;
}

}  // namespace

TEST_CASE("Lorenz (10, 28, 8/3): spectrum (0.9056, 0, -14.5723)", "[lyapunov]") {
  // Published: Sprott (2003), table A.1. Over T = 20000 the statistical error of λ1 is
  // a few 1e-3 (batch means, reported in r.errors), well inside the 2% (0.018) band.
  const LyapunovResult& r = lorenz_spectrum();
  REQUIRE(r.status == Status::ok);
  REQUIRE(r.exponents.size() == 3);
  INFO("exponents " << r.exponents.transpose() << ", errors " << r.errors.transpose());
  CHECK_THAT(r.exponents[0], WithinRel(0.9056, 0.02));
  CHECK(std::abs(r.exponents[1]) < 0.01);
  CHECK_THAT(r.exponents[2], WithinRel(-14.5723, 0.02));
  CHECK(r.errors.allFinite());
  CHECK(r.errors[0] < 0.02);
  // Sum = the trace of J, constant for Lorenz (the phase-volume invariant): every block's
  // Σ ln R_jj = ln det(flow) = −13.667 τ up to integration error, so 0.5% is generous.
  CHECK_THAT(r.exponents.sum(), WithinRel(Lorenz{}.divergence(), 0.005));
  // History: one row per block, the last row is the final estimate.
  REQUIRE(r.blocks == 40000);
  REQUIRE(r.history.rows() == 40000);
  REQUIRE(r.history.cols() == 3);
  CHECK(r.history_time[r.history_time.size() - 1] == 20000.0);
  CHECK((r.history.row(r.history.rows() - 1).transpose() - r.exponents).norm() == 0.0);
  CHECK(r.final_time == 20100.0);
}

TEST_CASE("linear systems: exponents are the real parts of the eigenvalues", "[lyapunov]") {
  // For x' = A x the exponents are Re(eig A), exactly. The start x0 = 0 keeps the trajectory
  // at the equilibrium (no overflow); the tangent flow is e^{At}. The finite-time estimate
  // differs from the limit by C/T, C = O(ln cond V) = O(1) (V: eigenvectors; C ≈ 1.2 was
  // measured for the 4-state case below), so T = 50000 gives ≤ 3e-5 absolute, inside 1e-3
  // relative even for the smallest |λ| = 0.1, while a wrong QR or start would be off by O(1).
  IntegratorSettings settings = lyapunov_settings();
  LyapunovOptions options;
  options.total_time = 50000.0;
  options.renormalisation_interval = 1.0;

  SECTION("upper triangular, distinct real eigenvalues") {
    // e_1 is an eigenvector (of the *smallest* eigenvalue): starting Q at the identity
    // would pin λ1 to −1. The generic start must find 0.5.
    Matrix a(3, 3);
    a << -1.0, 2.0, 0.5,  //
        0.0, 0.5, -1.0,   //
        0.0, 0.0, -0.2;
    const LyapunovResult r = lyapunov_spectrum(LinearSystem{a}, State(State::Zero(3)), 0.0, settings, options);
    REQUIRE(r.status == Status::ok);
    INFO(r.exponents.transpose());
    CHECK_THAT(r.exponents[0], WithinRel(0.5, 1e-3));
    CHECK_THAT(r.exponents[1], WithinRel(-0.2, 1e-3));
    CHECK_THAT(r.exponents[2], WithinRel(-1.0, 1e-3));
  }
  SECTION("a non-normal complex pair: two equal exponents") {
    // [[a, -4], [1, a]] has eigenvalues a ± 2i; the individual growth rates of a vector
    // oscillate within each rotation, but average to a.
    Matrix a(3, 3);
    a << 0.3, -4.0, 1.0,  //
        1.0, 0.3, 0.0,    //
        0.0, 0.0, -0.7;
    const LyapunovResult r = lyapunov_spectrum(LinearSystem{a}, State(State::Zero(3)), 0.0, settings, options);
    REQUIRE(r.status == Status::ok);
    INFO(r.exponents.transpose());
    CHECK_THAT(r.exponents[0], WithinRel(0.3, 1e-3));
    CHECK_THAT(r.exponents[1], WithinRel(0.3, 1e-3));
    CHECK_THAT(r.exponents[2], WithinRel(-0.7, 1e-3));
  }
  SECTION("k < n: only the largest exponents") {
    Matrix a = Matrix::Zero(4, 4);
    a.diagonal() << -0.4, 0.1, -2.0, 0.6;
    a(0, 3) = 1.0;
    options.count = 2;
    const LyapunovResult r = lyapunov_spectrum(LinearSystem{a}, State(State::Zero(4)), 0.0, settings, options);
    REQUIRE(r.exponents.size() == 2);
    CHECK_THAT(r.exponents[0], WithinRel(0.6, 1e-3));
    CHECK_THAT(r.exponents[1], WithinRel(0.1, 1e-3));
  }
}

TEST_CASE("Rössler (0.2, 0.2, 5.7): largest exponent 0.071", "[lyapunov]") {
  // Sprott (2003): λ1 = 0.0714. The Rössler attractor mixes slowly (return time ~6), so
  // T = 50000 is used for a statistical error of ~1e-3, inside the ±0.005 band.
  LyapunovOptions options;
  options.count = 1;
  options.transient_time = 500.0;
  options.total_time = 50000.0;
  options.renormalisation_interval = 2.0;
  const State x0 = (State(3) << 1.0, 1.0, 0.0).finished();
  const LyapunovResult r = lyapunov_spectrum(Rossler{}, x0, 0.0, lyapunov_settings(), options);
  REQUIRE(r.status == Status::ok);
  INFO("lambda1 = " << r.exponents[0] << " +- " << r.errors[0]);
  CHECK_THAT(r.exponents[0], WithinAbs(0.071, 0.005));
  CHECK(r.errors[0] < 0.005);
}

TEST_CASE("two-trajectory largest exponent agrees with the spectrum's (Lorenz)", "[lyapunov]") {
  // Two independent estimators of the same λ1 over finite, different trajectories: they
  // must agree within 3 combined standard errors, sqrt(e1² + e2²) (a 3σ acceptance band
  // for two statistically independent estimates).
  TwoTrajectoryOptions options;
  options.transient_time = 100.0;
  options.total_time = 20000.0;
  options.renormalisation_interval = 0.5;
  const LyapunovResult two = largest_lyapunov_two_trajectory(Lorenz{}, lorenz_x0, 0.0, lyapunov_settings(), options);
  const LyapunovResult& spectrum = lorenz_spectrum();
  REQUIRE(two.status == Status::ok);
  REQUIRE(two.exponents.size() == 1);
  const double combined = std::hypot(two.errors[0], spectrum.errors[0]);
  INFO("two-trajectory " << two.exponents[0] << " +- " << two.errors[0] << ", spectrum " << spectrum.exponents[0]
                         << " +- " << spectrum.errors[0]);
  CHECK(std::isfinite(combined));
  CHECK(std::abs(two.exponents[0] - spectrum.exponents[0]) <= 3.0 * combined);
  CHECK_THAT(two.exponents[0], WithinRel(0.9056, 0.02));
  CHECK(two.history.rows() == two.blocks);
}

TEST_CASE("finite-difference tangent spectrum equals the analytic-tangent spectrum", "[lyapunov]") {
  // Same vector field with the jacobian hidden, so the tangent is differenced column by
  // column. Over a horizon short enough that the two (chaotic) trajectories cannot
  // decorrelate, the exponents must agree closely: the FD tangent differs from J·Q by
  // ~1e-10 relative and the step sequences differ slightly, which chaos amplifies by
  // e^{λ1 T} ≈ e^{9} over T = 10, i.e. to ~1e-6; we allow 1e-6 absolute (measured: 1e-8).
  const Lorenz lorenz;
  const WithoutJacobian<Lorenz> hidden{lorenz};
  LyapunovOptions options;
  options.transient_time = 10.0;
  options.total_time = 10.0;
  options.renormalisation_interval = 0.5;
  const LyapunovResult analytic = lyapunov_spectrum(lorenz, lorenz_x0, 0.0, lyapunov_settings(), options);
  const LyapunovResult fd = lyapunov_spectrum(hidden, lorenz_x0, 0.0, lyapunov_settings(), options);
  REQUIRE(analytic.status == Status::ok);
  REQUIRE(fd.status == Status::ok);
  INFO("analytic " << analytic.exponents.transpose() << ", fd " << fd.exponents.transpose());
  for (Eigen::Index j = 0; j < 3; ++j) CHECK_THAT(fd.exponents[j], WithinAbs(analytic.exponents[j], 1e-6));
}

TEST_CASE("finite-difference tangent over a long run reproduces the Lorenz spectrum", "[lyapunov]") {
  // Over T = 20000 the trajectories decorrelate, so the comparison is statistical: within
  // 3 combined standard errors (as for the two-trajectory check).
  const WithoutJacobian<Lorenz> hidden{Lorenz{}};
  const LyapunovResult fd = lyapunov_spectrum(hidden, lorenz_x0, 0.0, lyapunov_settings(), lorenz_options());
  const LyapunovResult& analytic = lorenz_spectrum();
  REQUIRE(fd.status == Status::ok);
  for (Eigen::Index j = 0; j < 3; ++j) {
    CHECK(std::abs(fd.exponents[j] - analytic.exponents[j]) <= 3.0 * std::hypot(fd.errors[j], analytic.errors[j]));
  }
}

TEST_CASE("Lyapunov options are validated and failures reported", "[lyapunov]") {
  const Lorenz lorenz;
  LyapunovOptions options;
  options.renormalisation_interval = 0.0;
  CHECK(lyapunov_spectrum(lorenz, lorenz_x0, 0.0, lyapunov_settings(), options).message ==
        "renormalisation_interval = 0 is outside (0, inf)");
  options = {};
  options.count = 4;
  const LyapunovResult r = lyapunov_spectrum(lorenz, lorenz_x0, 0.0, lyapunov_settings(), options);
  CHECK(r.status == Status::invalid_argument);
  CHECK(r.message == "count = 4 is outside [0, 3]");
  TwoTrajectoryOptions two;
  two.relative_separation = 0.0;
  CHECK(largest_lyapunov_two_trajectory(lorenz, lorenz_x0, 0.0, lyapunov_settings(), two).message ==
        "relative_separation = 0 is outside (0, 1)");

  // x' = x² from x = 1 blows up at t = 1: integration_failed, with the blocks done so far.
  struct BlowUp {
    Eigen::Index dimension() const { return 1; }
    void operator()(const State& x, State& dxdt, double /*t*/) const { dxdt[0] = x[0] * x[0]; }
  };
  LyapunovOptions blow;
  blow.total_time = 2.0;
  blow.renormalisation_interval = 0.25;
  const LyapunovResult failed = lyapunov_spectrum(BlowUp{}, State::Constant(1, 1.0), 0.0, lyapunov_settings(), blow);
  CHECK(failed.status == Status::integration_failed);
  CHECK(failed.blocks == 3);  // blocks ending at 0.25, 0.5, 0.75 complete
  CHECK(failed.history.rows() == 3);

  // An unattainable tolerance gives not_converged, with the estimate still returned.
  LyapunovOptions strict;
  strict.total_time = 40.0;
  strict.renormalisation_interval = 0.5;
  strict.tolerance = 1e-9;
  const LyapunovResult loose = lyapunov_spectrum(lorenz, lorenz_x0, 0.0, lyapunov_settings(), strict);
  CHECK(loose.status == Status::not_converged);
  CHECK_THAT(loose.message, Contains("exceeds tolerance"));
  CHECK(loose.exponents.allFinite());
}
