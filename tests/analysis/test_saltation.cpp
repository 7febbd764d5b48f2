// The tangent flow across a switching surface (tangent.hpp: the saltation matrix; the
// integrator's state jumps), against the closed-form flow map of a piecewise-constant field.
//
// Two constant fields meet on the line p·x = 1: f = a where p·x ≤ 1 and f = b beyond. From
// x0 with p·x0 < 1 the trajectory meets the line at t* = (1 − p·x0)/(p·a), so
//     x(T) = x0 + a t* + b (T − t*),   ∂x(T)/∂x0 = I + (b − a) pᵀ/(p·a)
// for T > t*. Either side J = 0 (given exactly, so that no finite difference straddles the
// switch), so the whole derivative is the jump: without it Q would stay I.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "tether/analysis/chaos_indicators.hpp"
#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/tangent.hpp"
#include "tether/integrator.hpp"

using namespace tether;
using namespace tether::analysis;

namespace {

struct Refraction {
  struct Switch {
    double value;
  };
  Eigen::Vector2d p{1.0, 2.0}, a{1.0, 0.5}, b{-0.3, 1.5};
  Eigen::Index dimension() const { return 2; }
  void operator()(const State& x, State& dxdt, double) const { dxdt = p.dot(x) > 1.0 ? b : a; }
  Matrix jacobian(const State&, double) const { return Matrix::Zero(2, 2); }
  std::vector<Switch> switches(const State& x) const { return {{p.dot(x) - 1.0}}; }

  double crossing_time(const State& x0) const { return (1.0 - p.dot(x0)) / p.dot(a); }
  Matrix flow_derivative() const { return Matrix::Identity(2, 2) + (b - a) * p.transpose() / p.dot(a); }
};

// The same field with its switch hidden: no saltation.
struct HiddenSwitch {
  Refraction field;
  Eigen::Index dimension() const { return 2; }
  void operator()(const State& x, State& dxdt, double t) const { field(x, dxdt, t); }
  Matrix jacobian(const State& x, double t) const { return field.jacobian(x, t); }
};

IntegratorSettings settings() {
  IntegratorSettings s;
  s.rtol = s.atol = 1e-10;
  return s;
}

template <class S>
State flow(DenseIntegrator<S>& integrator, double t_end) {
  State y;
  analysis::detail::advance_to(integrator, t_end, y);
  return y;
}

const State x0 = (State(2) << 0.1, 0.2).finished();

}  // namespace

// Tolerances. The jump needs f on either side, exact here, and ∇g by central differences,
// exact for a linear g but for the rounding ε|g|/h ≈ 2e-11 (measured: 1.3e-11 in Q): 1e-9.
// The trajectory is as accurate as an explicit Runge-Kutta step across a jump of f, whose
// error O(h Δf) the embedded estimate underrates: at rtol = atol = 1e-10, 4.4e-9 in x(T)
// without the switch declared and 5.6e-9 with it, and the dense output's crossing 1.5e-8 from
// t*: 1e-7.
TEST_CASE("saltation: the tangent flow across a switch is the flow map's derivative", "[tangent][saltation]") {
  const Refraction field;
  static_assert(HasStateJumps<TangentSystem<Refraction>> && !HasStateJumps<TangentSystem<HiddenSwitch>>);
  const double T = 1.0, t_switch = field.crossing_time(x0);
  REQUIRE(t_switch == Approx(0.25).epsilon(1e-15));

  const TangentSystem<Refraction> tangent(field, 2);
  DenseIntegrator<TangentSystem<Refraction>> integrator(tangent, settings());
  integrator.initialize(tangent.pack(x0, Matrix::Identity(2, 2)), 0.0);
  const State y = flow(integrator, T);
  const State expected_end = x0 + field.a * t_switch + field.b * (T - t_switch);
  CHECK((tangent.state_part(y) - expected_end).norm() < 1e-7);
  CHECK((tangent.tangent_part(y) - field.flow_derivative()).norm() < 1e-9);

  // The same field without its switch: Q stays I, off by the whole jump.
  const TangentSystem<HiddenSwitch> hidden(HiddenSwitch{field}, 2);
  DenseIntegrator<TangentSystem<HiddenSwitch>> plain(hidden, settings());
  plain.initialize(hidden.pack(x0, Matrix::Identity(2, 2)), 0.0);
  CHECK((hidden.tangent_part(flow(plain, T)) - Matrix::Identity(2, 2)).norm() < 1e-12);
}

TEST_CASE("saltation: a step ends at the switch, and a restart there keeps the jump once", "[tangent][saltation]") {
  const Refraction field;
  const TangentSystem<Refraction> tangent(field, 2);
  const double t_switch = field.crossing_time(x0);
  DenseIntegrator<TangentSystem<Refraction>> integrator(tangent, settings());
  integrator.initialize(tangent.pack(x0, Matrix::Identity(2, 2)), 0.0);
  const auto side = [&](const State& y) { return field.switches(tangent.state_part(y))[0].value; };
  while (side(integrator.current_state()) <= 0.0) integrator.step();
  // The step that crossed ends at the switch, on the far side, before the jump (Q = I).
  CHECK(std::abs(integrator.current_time() - t_switch) < 1e-7);
  CHECK((tangent.tangent_part(integrator.current_state()) - Matrix::Identity(2, 2)).norm() == 0.0);

  SECTION("continuing applies the jump") {
    CHECK((tangent.tangent_part(flow(integrator, 1.0)) - field.flow_derivative()).norm() < 1e-9);
  }
  SECTION("a restart at the switch, with the state read there, applies it once") {
    const State at_switch = integrator.current_state();
    integrator.restart(at_switch, integrator.current_time());
    CHECK((tangent.tangent_part(integrator.current_state()) - field.flow_derivative()).norm() < 1e-9);
    CHECK((tangent.tangent_part(flow(integrator, 1.0)) - field.flow_derivative()).norm() < 1e-9);
  }
  SECTION("a restart before the switch finds it again") {
    const double t_before = integrator.previous_time();
    State before;
    integrator.state_at(t_before, before);
    integrator.restart(before, t_before);
    CHECK((tangent.tangent_part(flow(integrator, 1.0)) - field.flow_derivative()).norm() < 1e-9);
  }
}

// Two switches 1e-9 apart, crossed within one accepted step: x' = 1 and y' = c0, c1, c2 in
// x < a, a < x < a + w, x > a + w. Then y(T) = y0 + c0 (a − x0) + c1 w + c2 (T − a − w + x0),
// so ∂y(T)/∂x0 = c2 − c0: the two saltations add c1 − c0 and c2 − c1, and missing either
// leaves c2 − c1 or c1 − c0.
struct Layers {
  struct Switch {
    double value;
  };
  double a = 0.3, w = 1e-9;
  Eigen::Vector3d c{0.5, -2.0, 1.5};
  Eigen::Index dimension() const { return 2; }
  // The branch is chosen from the switch values themselves (x > a + w would round differently).
  void operator()(const State& x, State& dxdt, double) const {
    const std::vector<Switch> s = switches(x);
    dxdt[0] = 1.0;
    dxdt[1] = s[1].value > 0.0 ? c[2] : s[0].value > 0.0 ? c[1] : c[0];
  }
  Matrix jacobian(const State&, double) const { return Matrix::Zero(2, 2); }
  std::vector<Switch> switches(const State& x) const { return {{x[0] - a}, {x[0] - a - w}}; }
};

TEST_CASE("saltation: two switches in one step both jump, in the order of time", "[tangent][saltation]") {
  const Layers field;
  const TangentSystem<Layers> tangent(field, 2);
  DenseIntegrator<TangentSystem<Layers>> integrator(tangent, settings());
  integrator.initialize(tangent.pack(x0, Matrix::Identity(2, 2)), 0.0);
  const Matrix q = tangent.tangent_part(flow(integrator, 1.0));
  CHECK(std::abs(q(1, 0) - (field.c[2] - field.c[0])) < 1e-9);  // ∇g's rounding, as above
  CHECK(std::abs(q(0, 0) - 1.0) < 1e-12);
  CHECK((q.col(1) - Eigen::Vector2d(0.0, 1.0)).norm() < 1e-12);
}

// MEGNO's z = ∫ s d(ln|δ|)/ds gains t* ln(|Sδ|/|δ|) at the jump, and the finite-time λ1 is
// ln|δ(T)|/T with |δ(0)| = 1: closed forms, from the vectors chaos_indicators starts with.
// Tolerances: λ1 as Q above; z takes t* from the located switch, 1.5e-8 off, 6e-8 of t*.
TEST_CASE("saltation: MEGNO and the finite-time exponent see the jump", "[chaos][saltation]") {
  const Refraction field;
  const double T = 1.0, t_switch = field.crossing_time(x0);
  ChaosOptions options;
  options.total_time = T;
  options.renormalisation_interval = T;
  const ChaosResult r = chaos_indicators(field, x0, 0.0, settings(), options);
  REQUIRE(r.status == Status::ok);
  const State delta = analysis::detail::generic_orthonormal(2, 2).col(0);
  const double growth = std::log((field.flow_derivative() * delta).norm());
  CHECK(r.lyapunov == Approx(growth / T).epsilon(1e-9));
  CHECK(r.megno_instant == Approx(2.0 * t_switch * growth / T).epsilon(1e-6));
}

// The same jump when a renormalisation falls inside the switch's bracket (lo, hi]: the first
// block ends at hi, where the step was cut, and chaos_indicators restarts from the
// renormalised vectors there, so the restart must apply the jump (DenseIntegrator::restart).
// Two blocks of length hi: δ is unchanged in the first (J = 0), jumps to Sδ at the restart and
// stays there, so λ1 = ln|Sδ|/(2 hi) and MEGNO's Y(2 hi) = 2 (hi ln|Sδ|)/(2 hi) = ln|Sδ|. A
// restart that dropped the jump would give 0 for both. Tolerances: λ1 as Q above; Y to 1e-9
// too, since the jump's s is the block's end hi itself, not a located t* as above.
TEST_CASE("saltation: MEGNO's jump at a renormalisation inside the switch's bracket", "[chaos][saltation]") {
  const Refraction field;
  const analysis::detail::MegnoSystem<Refraction> megno(field, 1.0, 0.0);
  const IntegratorSettings s = tangent_settings(settings(), megno.tangent());
  State y0 = State::Zero(megno.dimension());
  y0.head(megno.tangent().dimension()) = megno.tangent().pack(x0, analysis::detail::generic_orthonormal(2, 2));
  // The bracket's far end, from the same integration as chaos_indicators' first block.
  DenseIntegrator<analysis::detail::MegnoSystem<Refraction>> probe(megno, s);
  probe.initialize(y0, 0.0);
  while (field.switches(probe.current_state().head(2))[0].value <= 0.0) probe.step();
  const double hi = probe.current_time();
  REQUIRE(std::abs(hi - field.crossing_time(x0)) < 1e-7);

  ChaosOptions options;
  options.total_time = 2.0 * hi;
  options.renormalisation_interval = hi;
  const ChaosResult r = chaos_indicators(field, x0, 0.0, settings(), options);
  REQUIRE(r.status == Status::ok);
  REQUIRE(r.blocks == 2);
  const double growth = std::log((field.flow_derivative() * analysis::detail::generic_orthonormal(2, 2).col(0)).norm());
  CHECK(r.lyapunov == Approx(growth / (2.0 * hi)).epsilon(1e-9));
  CHECK(r.megno_instant == Approx(growth).epsilon(1e-9));
}
