// Equilibria of the reduced two-DOF model: found by Newton (not supplied), their
// Jacobian, eigen-decomposition, stability types and periods against closed forms.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <map>
#include <string>

#include "tether/analysis/equilibria.hpp"
#include "tether/analysis/test_systems.hpp"
#include "tether/constants.hpp"
#include "tether/integrator.hpp"
#include "tether/models/reduced_model.hpp"

using namespace tether;
using analysis::StabilityType;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();
constexpr double pi = constants::pi;

ReducedModel paper_model() {
  Case c;
  c.model.type = ModelType::reduced;
  return ReducedModel::from_case(c);
}

// S at rest at K angles, on two rings: the unstretched length l and the vertical static distance.
std::vector<State> ring_seeds(const ReducedModel& m, int K) {
  std::vector<State> seeds;
  for (int k = 0; k < K; ++k) {
    const double th = (k + 0.5) * 2 * pi / K, l = m.parameters().length;
    State q = State::Zero(4);
    q[0] = l * std::sin(th);
    q[2] = -l * std::cos(th);
    seeds.push_back(q);
    seeds.push_back(m.initial_state(th, 0.0));
  }
  return seeds;
}

// Round-off scale of the reduced RHS: the balance of gravity μ/r0² ≈ 8.8 m/s² against the
// frame acceleration, and the spring k (s − l) with s known to ε l.
double rounding_scale(const ReducedModel& m) {
  const auto& p = m.parameters();
  const double r0 = p.orbit.radius(0.0);
  return eps * (p.mu / (r0 * r0) + p.stiffness * p.length);
}

struct Found {
  std::map<std::string, analysis::Root> by_name;
};

Found find_four(const ReducedModel& m) {
  analysis::NewtonOptions opt;
  opt.residual_tolerance = 16 * rounding_scale(m);
  const analysis::RootsResult r = analysis::find_equilibria(m, ring_seeds(m, 16), 0.0, opt);
  REQUIRE(r.status == analysis::Status::ok);
  Found f;
  for (const analysis::Root& root : r.roots) {
    const double th = m.pitch(root.state, 0.0);
    const std::string name = std::abs(th) < pi / 4 ? "down" : std::abs(th) > 3 * pi / 4 ? "up" : th > 0 ? "along+" : "along-";
    f.by_name[name] = root;
  }
  return f;
}

double pitch_of(const ReducedModel& m, const State& q) { return m.pitch(q, 0.0); }

}  // namespace

TEST_CASE("reduced model: Newton finds exactly four equilibria from seeds around M", "[equilibria][reduced]") {
  const ReducedModel m = paper_model();
  analysis::NewtonOptions opt;
  // Justification: every residual component is a sum of terms up to μ/r0² ≈ 8.8 m/s² (the
  // gravity/frame balance) and k·l ≈ 50 m/s² (spring force from a distance known to ε l),
  // so an exact root evaluates to a few ε·(μ/r0² + k l) ≈ 1.3e-14 m/s²; 16× that admits no
  // false root (a pitch error of 1e-12 rad already leaves 3n²l·1e-12 ≈ 4e-14 m/s²).
  opt.residual_tolerance = 16 * rounding_scale(m);
  const analysis::RootsResult r = analysis::find_equilibria(m, ring_seeds(m, 16), 0.0, opt);
  REQUIRE(r.status == analysis::Status::ok);
  CHECK(r.failed == 0);
  REQUIRE(r.roots.size() == 4);
  const double r0 = m.parameters().orbit.radius(0.0), l = m.parameters().length;
  int down = 0, up = 0, along_plus = 0, along_minus = 0;
  for (const analysis::Root& root : r.roots) {
    State f(4);
    m(root.state, f, 0.0);
    CHECK(f.lpNorm<Eigen::Infinity>() <= 16 * rounding_scale(m));
    CHECK(root.state[1] == 0.0);  // at rest in the orbital frame
    CHECK(root.state[3] == 0.0);
    const double th = pitch_of(m, root.state);
    if (std::abs(th) < 1e-12) ++down;
    else if (std::abs(std::abs(th) - pi) < 1e-12) ++up;
    else if (th > 0) {
      ++along_plus;
      CHECK_THAT(th, WithinAbs(pi / 2 - l / (2 * r0), 1e-6));
      CHECK_THAT(th, WithinAbs(1.57005, 5e-6));  // the paper's quoted value
      // S on M's circular orbit at exactly the unstretched length (physics.md §6).
      CHECK_THAT(std::hypot(root.state[0], root.state[2]), WithinAbs(l, 1e-9));
      CHECK_THAT(std::hypot(root.state[0], root.state[2] + r0), WithinAbs(r0, 1e-6));
    } else {
      ++along_minus;
      CHECK_THAT(th, WithinAbs(-(pi / 2 - l / (2 * r0)), 1e-6));
    }
  }
  CHECK(down == 1);
  CHECK(up == 1);
  CHECK(along_plus == 1);
  CHECK(along_minus == 1);
}

TEST_CASE("reduced model: the analytic Jacobian agrees with the shared finite difference", "[equilibria][reduced]") {
  const ReducedModel m = paper_model();
  const Found f = find_four(m);
  std::vector<State> points;
  for (const auto& [name, root] : f.by_name) points.push_back(root.state);
  State generic(4);
  generic << 3000.0, 0.4, -9500.0, -0.2;
  points.push_back(generic);
  for (const State& q : points) {
    const Matrix analytic = m.jacobian(q, 0.0);
    const Matrix fd = analysis::finite_difference_jacobian(m, q, 0.0);
    // Central differences with h = ε^(1/3)|x| ≈ 0.06 m: error ≈ ε|f|/h + h²|f'''| ≈ 1e-13.
    // Entries are O(1) (the kinematic rows) down to O(1e-6) 1/s² (gravity gradient).
    CHECK((analytic - fd).lpNorm<Eigen::Infinity>() <= 1e-9);
    CHECK(std::abs(analytic(1, 0) - fd(1, 0)) <= 1e-6 * std::abs(analytic(1, 0)) + 1e-12);
  }
}

TEST_CASE("reduced model: eigen-decomposition satisfies J V = V D", "[equilibria][reduced]") {
  const ReducedModel m = paper_model();
  for (const auto& [name, root] : find_four(m).by_name) {
    const analysis::Linearisation lin = analysis::linearise(m, root.state, 0.0);
    REQUIRE(lin.status == analysis::Status::ok);
    const Eigen::MatrixXcd J = lin.jacobian.cast<std::complex<double>>();
    const Eigen::MatrixXcd residual = J * lin.eigenvectors - lin.eigenvectors * lin.eigenvalues.asDiagonal();
    CHECK(residual.norm() <= 1e3 * eps * J.norm() * lin.eigenvectors.norm());
  }
}

// Closed form at a vertical equilibrium, S at (0, ∓s): the linearised equations
//   δẍ = −a δx + 2n δẏ,  δÿ = −b δy − 2n δẋ,
//   a = μ/D³ − n² + k(s − l)/s,  b = k − n² − 2μ/D³,  D = r0 ∓ s,
// give λ⁴ + (a + b + 4n²) λ² + a b = 0. With the equilibrium condition, to first order in
// ε = s/r0: a = 3n²(1 ± 2ε) (the paper's μ(r_S⁻³ − r0⁻³) r0/l), b = k − a. With K = k + 4n²,
// ω² = [K ∓ sqrt(K² − 4ab)]/2 = ab/K + (ab)²/K³ + ..., and to first order in n²/k
//   ω_pitch² ≈ 3n² (1 ± 2ε)(1 − 4n²/k),   ω_long² = K − ω_pitch² ≈ k + n².
TEST_CASE("reduced model: down and up are centres with the analytic pitch and longitudinal periods",
          "[equilibria][reduced]") {
  const ReducedModel m = paper_model();
  const auto& p = m.parameters();
  const double n = p.orbit.mean_motion(), k = p.stiffness, mu = p.mu, r0 = p.orbit.radius(0.0), l = p.length;
  const Found f = find_four(m);
  for (const std::string name : {"down", "up"}) {
    const State& q = f.by_name.at(name).state;
    const analysis::Linearisation lin = analysis::linearise(m, q, 0.0);
    CHECK(lin.type == StabilityType::centre);
    for (const auto& lambda : lin.eigenvalues) CHECK(std::abs(lambda.real()) <= 1e-12 * std::abs(lambda));
    const std::vector<double> periods = lin.periods();
    REQUIRE(periods.size() == 2);

    const double s = std::hypot(q[0], q[2]);
    const double sign = name == "down" ? 1.0 : -1.0;
    const double D = r0 - sign * s;
    const double a = mu / (D * D * D) - n * n + k * (s - l) / s, b = k - n * n - 2 * mu / (D * D * D);
    const double B = a + b + 4 * n * n, disc = std::sqrt(B * B - 4 * a * b);
    const double exact_pitch = 2 * pi / std::sqrt((B - disc) / 2), exact_long = 2 * pi / std::sqrt((B + disc) / 2);
    CHECK_THAT(periods[0], WithinRel(exact_pitch, 1e-9));
    CHECK_THAT(periods[1], WithinRel(exact_long, 1e-9));

    const double e = s / r0;
    const double analytic_pitch = 2 * pi / (std::sqrt(3.0) * n * std::sqrt((1 + sign * 2 * e) * (1 - 4 * n * n / k)));
    const double analytic_long = 2 * pi / std::sqrt(k + n * n);
    CHECK_THAT(periods[0], WithinRel(analytic_pitch, 0.005));
    CHECK_THAT(periods[1], WithinRel(analytic_long, 0.005));
    // The uncorrected textbook values are within 0.5% too, but further off.
    CHECK(std::abs(periods[0] - analytic_pitch) < std::abs(periods[0] - 2 * pi / (std::sqrt(3.0) * n)));
    WARN(name << ": pitch " << periods[0] << " s (corrected analytic " << analytic_pitch << ", 2π/(√3 n) "
              << 2 * pi / (std::sqrt(3.0) * n) << "), longitudinal " << periods[1] << " s (corrected analytic "
              << analytic_long << ", 2π/√k " << 2 * pi / std::sqrt(k) << ")");
  }
}

TEST_CASE("reduced model: the along-orbit equilibria are saddles with a real pair ±λ", "[equilibria][reduced]") {
  const ReducedModel m = paper_model();
  const Found f = find_four(m);
  for (const std::string name : {"along+", "along-"}) {
    const analysis::Linearisation lin = analysis::linearise(m, f.by_name.at(name).state, 0.0);
    CHECK(lin.type == StabilityType::saddle);
    CHECK(lin.counts.unstable == 1);
    CHECK(lin.counts.stable == 1);
    // Sorted: the real pair first, +λ then −λ; then the longitudinal conjugate pair.
    const std::complex<double> plus = lin.eigenvalues[0], minus = lin.eigenvalues[1];
    CHECK(plus.real() > 1e-3);
    CHECK(std::abs(plus.imag()) <= lin.tolerance);
    CHECK_THAT(minus.real(), WithinRel(-plus.real(), 1e-9));
    CHECK(std::abs(lin.eigenvalues[2].real()) <= lin.tolerance);
    CHECK(lin.eigenvalues[2].imag() > 0.07);
  }
}

TEST_CASE("reduced model: a perturbed along-orbit equilibrium departs at the unstable eigenvalue",
          "[equilibria][reduced]") {
  const ReducedModel m = paper_model();
  const State eq = find_four(m).by_name.at("along+").state;
  const analysis::Linearisation lin = analysis::linearise(m, eq, 0.0);
  const double lambda = lin.eigenvalues[0].real();
  // θ = θ* + 1e-6: rotate S about M by 1e-6 rad at the same distance, at rest.
  const double d = 1e-6, c = std::cos(d), s = std::sin(d);
  State q0 = eq;
  // θ = atan2(x, −y): increasing θ rotates (x, −y) counter-clockwise.
  const double X = eq[0], Yn = -eq[2];
  q0[0] = c * X + s * Yn;
  q0[2] = -(-s * X + c * Yn);
  REQUIRE_THAT(m.pitch(q0, 0.0) - m.pitch(eq, 0.0), WithinAbs(1e-6, 1e-12));
  IntegratorSettings settings;
  settings.rtol = 1e-13;
  settings.atol = 1e-12;
  std::vector<double> t, logdev;
  integrate_observed(m, q0, 0.0, 12.0 / lambda, 5.0, settings, [&](double time, const State& q) {
    t.push_back(time);
    logdev.push_back(std::log(std::hypot(q[0] - eq[0], q[2] - eq[2])));
    return true;
  });
  // Fit log|δ| over [4/λ, 10/λ]: by 4/λ the stable component has fallen e^−8 behind the
  // unstable one; by 10/λ the deviation, 1e-2 m at the start, is ~1e2 m, 1% of the tether,
  // so the motion is still linear to about 1%. The longitudinal ripple averages out.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int count = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < 4.0 / lambda || t[i] > 10.0 / lambda) continue;
    sx += t[i];
    sy += logdev[i];
    sxx += t[i] * t[i];
    sxy += t[i] * logdev[i];
    ++count;
  }
  const double slope = (count * sxy - sx * sy) / (count * sxx - sx * sx);
  WARN("growth rate: fitted " << slope << " 1/s, eigenvalue " << lambda << " 1/s");
  CHECK_THAT(slope, WithinRel(lambda, 0.05));
}

TEST_CASE("classify: the textbook types of planar systems", "[equilibria]") {
  using V = Eigen::VectorXcd;
  auto v = [](std::complex<double> a, std::complex<double> b) {
    V x(2);
    x << a, b;
    return x;
  };
  const double tol = 1e-9;
  CHECK(analysis::classify(v({0, 1}, {0, -1}), tol) == StabilityType::centre);
  CHECK(analysis::classify(v({1, 0}, {-1, 0}), tol) == StabilityType::saddle);
  CHECK(analysis::classify(v({-1, 0}, {-2, 0}), tol) == StabilityType::stable_node);
  CHECK(analysis::classify(v({-1, 2}, {-1, -2}), tol) == StabilityType::stable_focus);
  CHECK(analysis::classify(v({1, 0}, {2, 0}), tol) == StabilityType::unstable_node);
  CHECK(analysis::classify(v({1, 2}, {1, -2}), tol) == StabilityType::unstable_focus);
  CHECK(analysis::classify(v({-1, 0}, {0, 0}), tol) == StabilityType::centre_stable);
  CHECK(analysis::classify(v({1, 0}, {0, 0}), tol) == StabilityType::centre_unstable);
}

// The algorithms are generic over the System concept: the Lorenz system's three equilibria,
// the origin and C± = (±sqrt(β(ρ−1)), ±sqrt(β(ρ−1)), ρ−1), found by Newton with the
// finite-difference Jacobian (a wrapper hides the analytic one) and classified.
namespace {
struct LorenzWithoutJacobian {
  analysis::Lorenz lorenz;
  Eigen::Index dimension() const { return 3; }
  void operator()(const State& x, State& dxdt, double t) const { lorenz(x, dxdt, t); }
};
}  // namespace

TEST_CASE("find_equilibria and classify on the Lorenz system", "[equilibria]") {
  const LorenzWithoutJacobian sys;
  std::vector<State> seeds;
  for (double a : {-12.0, -1.0, 1.0, 12.0}) seeds.push_back((State(3) << a, a, 20.0).finished());
  const analysis::RootsResult r = analysis::find_equilibria(sys, seeds, 0.0);
  REQUIRE(r.roots.size() == 3);
  const double c = std::sqrt(8.0 / 3.0 * 27.0);
  int origin = 0, wings = 0;
  for (const analysis::Root& root : r.roots) {
    const analysis::Linearisation lin = analysis::linearise(sys, root.state, 0.0);
    const analysis::Linearisation exact = analysis::linearise(sys.lorenz, root.state, 0.0);
    CHECK((lin.eigenvalues - exact.eigenvalues).cwiseAbs().maxCoeff() <= 1e-8);
    CHECK(lin.type == StabilityType::saddle);
    if (root.state.norm() < 1e-12) {
      ++origin;
      CHECK(lin.counts.unstable == 1);  // one real unstable direction, two stable
    } else {
      ++wings;
      CHECK_THAT(std::abs(root.state[0]), WithinRel(c, 1e-12));
      CHECK_THAT(root.state[2], WithinRel(27.0, 1e-12));
      CHECK(lin.counts.unstable == 2);  // the complex pair 0.094 ± 10.19i
      CHECK_THAT(lin.eigenvalues[1].imag(), WithinRel(10.1945, 1e-4));
    }
  }
  CHECK(origin == 1);
  CHECK(wings == 2);
}
