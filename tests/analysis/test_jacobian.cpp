// Finite-difference jacobian, directional derivative and the tangent wrapper against
// analytic jacobians.
#include <catch2/catch.hpp>

#include <Eigen/Core>

#include <cmath>
#include <limits>

#include "tether/analysis/jacobian.hpp"
#include "tether/analysis/poincare.hpp"
#include "tether/analysis/tangent.hpp"
#include "tether/analysis/test_systems.hpp"

using namespace tether;
using namespace tether::analysis;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

// A non-polynomial field, so that the O(h²) truncation error of the central difference is
// actually exercised: f = (sin(x0)·x1, exp(x0/2) + x1³).
struct Trigonometric {
  Eigen::Index dimension() const { return 2; }
  void operator()(const State& x, State& dxdt, double /*t*/) const {
    dxdt[0] = std::sin(x[0]) * x[1];
    dxdt[1] = std::exp(0.5 * x[0]) + x[1] * x[1] * x[1];
  }
  Matrix jacobian(const State& x, double /*t*/) const {
    Matrix j(2, 2);
    j << std::cos(x[0]) * x[1], std::sin(x[0]), 0.5 * std::exp(0.5 * x[0]), 3.0 * x[1] * x[1];
    return j;
  }
};

// Worst entry error of the FD jacobian, each entry scaled by the rounding-error bound
// ε·max|f|/h_j of column j: for a quadratic field the truncation error is zero and what
// remains is rounding, so the scaled error must be O(1).
template <System S>
double scaled_fd_error(const S& sys, const State& x) {
  const Matrix fd = finite_difference_jacobian(sys, x, 0.0);
  const Matrix exact = sys.jacobian(x, 0.0);
  State f(x.size());
  sys(x, f, 0.0);
  double worst = 0.0;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double h = std::cbrt(eps) * std::max(std::abs(x[j]), 1.0);
    const double bound = eps * std::max(f.cwiseAbs().maxCoeff(), 1.0) / h;
    worst = std::max(worst, (fd.col(j) - exact.col(j)).cwiseAbs().maxCoeff() / bound);
  }
  return worst;
}

}  // namespace

static_assert(HasJacobian<Lorenz> && HasJacobian<Rossler> && HasJacobian<LinearSystem>);
static_assert(System<WithoutJacobian<Lorenz>> && !HasJacobian<WithoutJacobian<Lorenz>>);
static_assert(HasSection<HarmonicOscillator> && HasSection<ForcedOscillator> && !HasSection<Lorenz>);
static_assert(System<TangentSystem<Lorenz>> && HasSection<TangentSystem<HarmonicOscillator>>);

TEST_CASE("finite-difference jacobian matches the analytic one (Lorenz, Rössler)", "[jacobian]") {
  // Both fields are quadratic, so the central difference has no truncation error and only
  // rounding remains: |ΔJ_ij| ≲ a few ε·|f|/h_j (h_j = ε^(1/3) max(|x_j|, 1)), i.e. ~1e-9
  // absolute for |f| ~ 100. We require the error below 10 such units.
  const Lorenz lorenz;
  const Rossler rossler;
  for (const State& x : {State(State::Constant(3, 1.0)), State((State(3) << -8.3, 4.1, 27.5).finished()),
                         State((State(3) << 1e-3, -15.0, 40.0).finished())}) {
    CHECK(scaled_fd_error(lorenz, x) < 10.0);
    CHECK(scaled_fd_error(rossler, x) < 10.0);
  }
}

TEST_CASE("finite-difference jacobian has the expected O(eps^(2/3)) accuracy on a non-polynomial field",
          "[jacobian]") {
  // Truncation h²|f'''|/6 plus rounding ε|f|/h with h = ε^(1/3)·max(|x|, 1) ≈ 6e-6·|x|:
  // both are ~ε^(2/3) ≈ 4e-11 relative at O(1) arguments; 1e-8 leaves a wide margin while
  // still failing for a first-order (one-sided) difference, whose error would be ~1e-5.
  const Trigonometric sys;
  const State x = (State(2) << 0.7, -1.3).finished();
  const Matrix fd = finite_difference_jacobian(sys, x, 0.0);
  const Matrix exact = sys.jacobian(x, 0.0);
  for (Eigen::Index i = 0; i < 2; ++i) {
    for (Eigen::Index j = 0; j < 2; ++j) CHECK_THAT(fd(i, j), WithinAbs(exact(i, j), 1e-8 * (1.0 + std::abs(exact(i, j)))));
  }
}

TEST_CASE("jacobian() dispatches: analytic when provided, finite differences otherwise", "[jacobian]") {
  const Lorenz lorenz;
  const WithoutJacobian<Lorenz> hidden{lorenz};
  const State x = (State(3) << 2.0, -3.0, 21.0).finished();
  const Matrix analytic = jacobian(lorenz, x, 0.0);
  CHECK((analytic - lorenz.jacobian(x, 0.0)).norm() == 0.0);  // the very same matrix
  const Matrix fd = jacobian(hidden, x, 0.0);
  CHECK((fd - analytic).cwiseAbs().maxCoeff() < 1e-7);       // rounding only (quadratic field)
  CHECK((fd - analytic).norm() > 0.0);                        // ... and it did take the FD path
}

TEST_CASE("directional derivative equals J·v (Lorenz, and a 132-state linear system)", "[jacobian]") {
  // Lorenz is quadratic: rounding only, ~ε|f|/δ with δ ≈ 6e-6·|x|/|v|; 1e-7 relative to |Jv|.
  const Lorenz lorenz;
  const State x = (State(3) << -5.0, 7.0, 30.0).finished();
  const State v = (State(3) << 0.3, -1.0, 2.5).finished();
  const State jv = directional_derivative(lorenz, x, v, 0.0);
  const State exact = lorenz.jacobian(x, 0.0) * v;
  CHECK((jv - exact).norm() <= 1e-7 * exact.norm());

  // 132 states, the size of the full tether model; a linear field is differenced exactly
  // up to rounding, ε·‖A‖‖x‖/δ ~ 1e-10 relative.
  const Eigen::Index n = 132;
  const LinearSystem linear{Matrix::Random(n, n)};
  const State y = State::Random(n);
  const State w = State::Random(n);
  const State jw = directional_derivative(linear, y, w, 0.0);
  const State exact_w = linear.a * w;
  CHECK((jw - exact_w).norm() <= 1e-8 * exact_w.norm());
  CHECK(directional_derivative(linear, y, State(State::Zero(n)), 0.0).norm() == 0.0);
}

TEST_CASE("tangent system: x' = f(x), Q' = J Q, with analytic or finite-difference J", "[jacobian][tangent]") {
  const Rossler rossler;
  const Eigen::Index n = 3;
  const Eigen::Index k = 2;
  const TangentSystem<Rossler> analytic(rossler, k);
  const TangentSystem<WithoutJacobian<Rossler>> fd(WithoutJacobian<Rossler>{rossler}, k);
  REQUIRE(analytic.dimension() == n * (k + 1));
  REQUIRE(fd.dimension() == n * (k + 1));

  const State x = (State(3) << 3.0, -4.0, 0.5).finished();
  const Matrix q = (Matrix(3, 2) << 1.0, 0.2, -0.5, 1.0, 0.25, -2.0).finished();
  const State y = analytic.pack(x, q);
  CHECK(analytic.state_part(y) == x);
  CHECK(analytic.tangent_part(y) == q);

  State dy_analytic(analytic.dimension());
  State dy_fd(fd.dimension());
  analytic(y, dy_analytic, 0.0);
  fd(y, dy_fd, 0.0);
  State f(3);
  rossler(x, f, 0.0);
  CHECK(dy_analytic.head(n) == f);
  const Matrix jq = rossler.jacobian(x, 0.0) * q;
  CHECK((analytic.tangent_part(dy_analytic) - jq).norm() <= 1e-14 * jq.norm());
  // Rössler is quadratic: the FD column differs from J q_c by rounding only.
  CHECK((fd.tangent_part(dy_fd) - jq).norm() <= 1e-8 * jq.norm());

  CHECK_THROWS_WITH(TangentSystem<Rossler>(rossler, 4), "tangent vector count k = 4 is outside [1, 3]");
}

TEST_CASE("tangent flow: the step sequence does not depend on the tangent vectors' scale", "[jacobian][tangent]") {
  // Q' = J Q is linear: Q0 scaled by 2^30 (exact in binary) must give the same steps and
  // 2^30 Q, bit for bit, because the error measure takes each column relative to its norm
  // (integrator.hpp, ErrorChecker). Against a fixed atol the grown columns took other steps.
  const Lorenz lorenz;
  const TangentSystem<Lorenz> tangent(lorenz, 2);
  const State x = (State(3) << 1.0, 1.0, 20.0).finished();
  const Matrix q = (Matrix(3, 2) << 1.0, 0.0, 0.0, 1.0, 0.0, 0.0).finished();
  const double scale = std::ldexp(1.0, 30);
  IntegratorSettings s;
  s.rtol = s.atol = 1e-10;
  DenseIntegrator<TangentSystem<Lorenz>> unit(tangent, tangent_settings(s, tangent)),
      grown(tangent, tangent_settings(s, tangent));
  unit.initialize(tangent.pack(x, q), 0.0);
  grown.initialize(tangent.pack(x, scale * q), 0.0);
  while (unit.current_time() < 2.0) {
    unit.step();
    grown.step();
    REQUIRE(grown.current_time() == unit.current_time());
  }
  CHECK(tangent.state_part(grown.current_state()) == tangent.state_part(unit.current_state()));
  CHECK(tangent.tangent_part(grown.current_state()) == scale * tangent.tangent_part(unit.current_state()));
  CHECK(grown.counters().rejected_steps == unit.counters().rejected_steps);
}

TEST_CASE("tangent system forwards the base section", "[jacobian][tangent]") {
  const HarmonicOscillator osc{2.0};
  const TangentSystem<HarmonicOscillator> tangent(osc, 1);
  const State y = tangent.pack((State(2) << -0.25, 1.0).finished(), Matrix::Identity(2, 1));
  CHECK(tangent.section(y, 0.0) == -0.25);
}
