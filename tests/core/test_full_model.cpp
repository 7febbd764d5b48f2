// Full lumped-mass model against the paper's Figs. 3-4 and against its invariant.
#include <catch2/catch.hpp>
#include <cmath>

#include "sampled_run.hpp"
#include "tether/analysis/periods.hpp"
#include "tether/constants.hpp"
#include "tether/models/full_model.hpp"
#include "tether/settings.hpp"

using namespace tether;
using Catch::Matchers::WithinRel;
using Catch::Matchers::WithinAbs;

namespace {

Case fig4_case() {
  Case c;  // defaults: n = 20, 350 km circular, α_d = 0.05 s
  c.initial.pitch_rate = 5e-5;
  return c;
}

struct Periods {
  double lateral, longitudinal;
};

Periods fig4_periods(double rtol, const char* stepper = "dopri5") {
  Case c = fig4_case();
  c.integrator.rtol = c.integrator.atol = rtol;
  c.integrator.stepper = stepper;
  const FullModel model = FullModel::from_case(c);
  const auto run = testing::sample(model, model.initial_state(0.0, 5e-5), 10980.0, 1.0, integrator_settings(c));
  const auto lateral = mean_period(upward_crossings(run.time, run.lateral));
  const auto longitudinal = mean_period(upward_crossings(run.time, derivative(run.time, run.longitudinal)));
  REQUIRE(lateral);
  REQUIRE(longitudinal);
  return {*lateral, *longitudinal};
}

}  // namespace

TEST_CASE("relative equilibrium: every node at rest in the rotating frame", "[full]") {
  const FullModel model = FullModel::from_case(Case{});
  const State x = model.initial_state(0.0, 0.0);
  State dx(x.size());
  model(x, dx, 0.0);
  // In the frame rotating at Ω each node's inertial acceleration is the centripetal −Ω² r_i.
  // Round-off floor: a segment length ~|ρ| ε = 2e-12 m gives a tension error (EA/l_e) 2e-12 =
  // 2e-10 N, i.e. 1e-10 m/s² on a 2.5 kg bead; we allow 1e-9 m/s², 2.5e-8 of the 0.04 m/s²
  // gravity-gradient acceleration at S. M (1e6 kg) sees the same force error /4e5.
  const double W2 = std::pow(model.equilibrium_rate(), 2);
  const Vec3 rM = model.mother_position(x);
  const Vec3 aM = dx.segment<3>(model.velocity_index(0));
  CHECK((aM + W2 * rM).norm() < 1e-12);
  for (int i = 1; i < model.node_count(); ++i) {
    const Vec3 rel_acc = dx.segment<3>(model.velocity_index(i));
    INFO("node " << i);
    CHECK((rel_acc + W2 * model.relative_position(x, i)).norm() < 1e-9);
  }
  // physics.md §3: the centre of mass sits about 10 m below M.
  double m = 0, moment = 0;
  for (int i = 0; i < model.node_count(); ++i) {
    m += model.node_mass(i);
    if (i) moment += model.node_mass(i) * model.relative_position(x, i).norm();
  }
  CHECK_THAT(moment / m, WithinAbs(10.0, 1.0));
}

TEST_CASE("Fig. 3: the relative equilibrium holds over two orbits", "[full][paper]") {
  const Case c;
  const FullModel model = FullModel::from_case(c);
  const auto run = testing::sample(model, model.initial_state(0.0, 0.0), 10980.0, 10.0, integrator_settings(c));
  double worst = 0.0;
  for (double p : run.pitch) worst = std::max(worst, std::abs(p));
  INFO("max |θ| = " << worst);
  CHECK(worst < 1e-5);
}

TEST_CASE("Fig. 4: free lateral and longitudinal periods", "[full][paper]") {
  const Periods p = fig4_periods(1e-10);
  INFO("lateral " << p.lateral << " s, longitudinal " << p.longitudinal << " s");
  CHECK_THAT(p.lateral, WithinRel(3167.3, 0.003));     // paper: 3167.3 s numerical
  CHECK_THAT(p.longitudinal, WithinRel(89.7, 0.01));   // paper: 89.7 s numerical
  // The tether's mass adds about m_tether/3 to S: 2π sqrt((m_S + ρl/3) l / EA) = 89.6 s.
  CHECK_THAT(p.longitudinal, WithinRel(2 * constants::pi * std::sqrt((1000.0 + 50.0 / 3) * 1e4 / 5e4), 0.005));
}

TEST_CASE("Fig. 4 periods are converged in the tolerance", "[full][convergence]") {
  const Periods a = fig4_periods(1e-10), b = fig4_periods(5e-11);
  INFO("lateral " << a.lateral << " vs " << b.lateral << ", longitudinal " << a.longitudinal << " vs "
                  << b.longitudinal);
  CHECK_THAT(a.lateral, WithinRel(b.lateral, 1e-4));
  CHECK_THAT(a.longitudinal, WithinRel(b.longitudinal, 1e-4));
}

TEST_CASE("Fig. 4 periods agree between the steppers", "[full][convergence]") {
  // Second to fourth methods: RKF78 stepping onto each output time, DOP853's 7th-order dense
  // output and LSRK(13,4)'s Hermite one, against Dormand-Prince 5(4)'s dense output. At rtol = atol = 1e-10 the
  // trajectories differ by ~1e-9 m in x (measured), so a period found from zero crossings of
  // 1 s samples moves by far less than 1e-5 of itself unless a stepper or its interpolant is
  // wrong: 1e-5 is the bound, ten times tighter than the tolerance-convergence test's.
  const Periods a = fig4_periods(1e-10, "dopri5");
  for (const char* other : {"rkf78", "dop853", "lsrk134"}) {
    const Periods b = fig4_periods(1e-10, other);
    INFO(other << ": lateral " << b.lateral << " s against " << a.lateral << ", longitudinal " << b.longitudinal
               << " s against " << a.longitudinal);
    CHECK_THAT(b.lateral, WithinRel(a.lateral, 1e-5));
    CHECK_THAT(b.longitudinal, WithinRel(a.longitudinal, 1e-5));
  }
}

TEST_CASE("energy is conserved without damping", "[full][invariant]") {
  Case c;
  c.initial.pitch_rate = 5e-4;  // a 0.25 rad libration: 12.5 kJ of libration energy
  c.tether.damping = 0.0;
  c.integrator.rtol = c.integrator.atol = 1e-12;
  const FullModel model = FullModel::from_case(c);
  const State x0 = model.initial_state(0.0, c.initial.pitch_rate);
  const auto run = testing::sample(model, x0, 10980.0, 10980.0, integrator_settings(c));
  const auto e0 = model.energy(x0), e1 = model.energy(run.final_state);
  const double change = (e1.orbit - e0.orbit) + (e1.internal - e0.internal);
  const double total = std::abs(e0.orbit + e0.internal);
  INFO("ΔE = " << change << " J of |E| = " << total << " J; orbit part " << e1.orbit - e0.orbit);
  // Floor: M's absolute coordinates (6.7e6 m) are rounded at every one of ~5e4 steps, so
  // M's orbital energy (3e13 J) carries a round-off walk of a few J, 1e-13 of |E|; measured
  // |ΔE| stays below 6 J for rtol 1e-10..1e-13. The tolerance, 1e-12 |E| = 30 J, is 0.24% of
  // the libration energy, while the tether and M exchange 7.4e7 J over the run:
  const double tolerance = 1e-12 * total;
  CHECK(std::abs(change) < tolerance);
  CHECK(std::abs(e1.internal - e0.internal) > 1e6 * tolerance);
}

TEST_CASE("model rejects invalid parameters", "[full]") {
  Case c;
  c.model.nodes = 0;
  CHECK_THROWS_WITH(FullModel::from_case(c), Catch::Contains("model.nodes = 0") && Catch::Contains("[1, 1000]"));
}
