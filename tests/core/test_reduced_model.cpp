// Reduced two-DOF model: invariant, equilibrium and agreement with the full model.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "sampled_run.hpp"
#include "tether/analysis/jacobian.hpp"
#include "tether/analysis/periods.hpp"
#include "tether/constants.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

using namespace tether;
using Catch::Matchers::WithinRel;
using Catch::Matchers::WithinAbs;

TEST_CASE("reduced model: the static stretch is an equilibrium", "[reduced]") {
  const ReducedModel model = ReducedModel::from_case(Case{});
  const State q = model.initial_state(0.0, 0.0);
  State dq(q.size());
  model(q, dq, 0.0);
  // Force balance of ~1e-1 m/s² terms closes to round-off.
  CHECK(std::abs(dq[1]) < 1e-14);
  CHECK(std::abs(dq[3]) < 1e-14);
  // Static stretch ≈ m_S · 3 n² l / (EA/l) = 7.8 m for the paper's case.
  CHECK_THAT(model.equilibrium_distance() - 1e4, WithinRel(3 * std::pow(model.parameters().orbit.mean_motion(), 2) *
                                                             1e4 / model.parameters().stiffness,
                                                         0.01));
}

TEST_CASE("reduced model conserves its Jacobi integral on a circular orbit", "[reduced][invariant]") {
  Case c;
  c.model.type = ModelType::reduced;
  c.initial.pitch = 0.3;
  c.integrator.rtol = c.integrator.atol = 1e-12;
  for (SpringLaw law : {SpringLaw::two_sided, SpringLaw::tension_only}) {
    c.model.spring = law;
    const ReducedModel model = ReducedModel::from_case(c);
    const State q0 = model.initial_state(0.3, 2e-4);
    const auto run = testing::sample(model, q0, 4 * 5490.0, 4 * 5490.0, integrator_settings(c));
    // C ~ 6e7 m²/s²; the libration part is ~ (l θ̇)² ~ 4 m²/s². Require 1e-6 of the libration part.
    CHECK_THAT(model.jacobi_constant(run.final_state), WithinAbs(model.jacobi_constant(q0), 4e-6));
  }
}

TEST_CASE("reduced and full models agree on the lateral period", "[reduced][full][paper]") {
  Case c;
  c.initial.pitch_rate = 5e-5;
  const FullModel full = FullModel::from_case(c);
  const ReducedModel reduced = ReducedModel::from_case(c);
  const auto settings = integrator_settings(c);
  const auto a = testing::sample(full, full.initial_state(0, 5e-5), 10980.0, 1.0, settings);
  const auto b = testing::sample(reduced, reduced.initial_state(0, 5e-5), 10980.0, 1.0, settings);
  const auto pa = mean_period(upward_crossings(a.time, a.lateral));
  const auto pb = mean_period(upward_crossings(b.time, b.lateral));
  REQUIRE(pa);
  REQUIRE(pb);
  INFO("full " << *pa << " s, reduced " << *pb << " s");
  CHECK_THAT(*pb, WithinRel(*pa, 0.005));
}

TEST_CASE("reduced model: jacobian matches central differences and jacobian_product matches J V", "[reduced]") {
  // Elliptic (ν is the fifth state, its column carries d/dν of r0, ν̇, ν̈) and circular,
  // taut and slack (tension_only with s < l). Central differences (analysis/jacobian.hpp,
  // step h = ε^(1/3) max(|q_j|, 1)) err by the round-off of ÿ's largest terms, μ/r0² ≈ 9 m/s²,
  // over h: ε μ/(r0² h), 20 times that is the floor; above it, 1e-6 of each column's largest
  // entry, far below any wrong term.
  for (double e : {0.0, 0.2}) {
    for (SpringLaw law : {SpringLaw::two_sided, SpringLaw::tension_only}) {
      Case c;
      c.model.type = ModelType::reduced;
      c.model.spring = law;
      c.orbit.eccentricity = e;
      const ReducedModel m = ReducedModel::from_case(c);
      for (double stretch : {1.001, 0.999}) {
        State q = m.initial_state(0.4, 3e-4);
        q.segment(0, 4) *= stretch * 1e4 / m.equilibrium_distance();  // s just above or below l
        if (e > 0.0) q[4] = 1.1;
        const double t = 700.0;
        const Matrix analytic = m.jacobian(q, t);
        const Matrix fd = analysis::finite_difference_jacobian(m, q, t);
        INFO("e = " << e << ", stretch " << stretch << ", tension-only " << (law == SpringLaw::tension_only));
        const double eps = std::numeric_limits<double>::epsilon(), r0 = m.parameters().orbit.radius(e > 0.0 ? q[4] : 0.0);
        for (Eigen::Index col = 0; col < q.size(); ++col) {
          const double h = std::cbrt(eps) * std::max(std::abs(q[col]), 1.0);
          const double floor = 20.0 * eps * constants::mu_earth / (r0 * r0 * h);
          INFO("column " << col << ": J\n" << analytic.col(col) << "\nFD\n" << fd.col(col));
          CHECK((analytic.col(col) - fd.col(col)).cwiseAbs().maxCoeff() <=
                1e-6 * analytic.col(col).cwiseAbs().maxCoeff() + floor);
        }
        const Matrix v = Matrix::Random(q.size(), 3);
        Matrix jv(q.size(), 3);
        m.jacobian_product(q, t, v, jv);
        // The same products in the same order, but J V sums zeros as well: equal to rounding.
        CHECK((jv - analytic * v).cwiseAbs().maxCoeff() <= 1e-15 * (analytic.cwiseAbs() * v.cwiseAbs()).maxCoeff());
      }
    }
  }
}

TEST_CASE("ReducedModelLanes gives each lane the bits of ReducedModel's RHS", "[reduced][lanes]") {
  // One template computes both (ReducedModel::motion, BasicAnomalyRates), so any difference
  // would be a lane mixed up or a constant gathered wrongly. Four eccentricities, states
  // around the static stretch and, for the tension-only spring, inside the slack radius.
  std::mt19937_64 random(16);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (SpringLaw law : {SpringLaw::two_sided, SpringLaw::tension_only}) {
    std::vector<ReducedModel> models;
    for (double e : {0.05, 0.2, 0.3157, 0.4}) {
      Case c;
      c.model.type = ModelType::reduced;
      c.model.spring = law;
      c.orbit.eccentricity = e;
      models.push_back(ReducedModel::from_case(c));
    }
    const ReducedModelLanes lanes({&models[0], &models[1], &models[2], &models[3]});
    long differing = 0;
    for (int trial = 0; trial < 2000; ++trial) {
      Lanes q[ReducedModelLanes::dimension], dq[ReducedModelLanes::dimension];
      std::vector<State> one(lane_count, State(5));
      for (int i = 0; i < lane_count; ++i) {
        const double s = models[i].equilibrium_distance() * (1.0 + 0.01 * unit(random)) * (trial % 3 == 0 ? 0.5 : 1.0);
        const double angle = 3.0 * unit(random);
        one[i] << s * std::sin(angle), 0.1 * unit(random), -s * std::cos(angle), 0.1 * unit(random), 2e4 * unit(random);
        for (int c = 0; c < ReducedModelLanes::dimension; ++c) q[c][i] = one[i][c];
      }
      lanes(q, dq);
      for (int i = 0; i < lane_count; ++i) {
        State d(5);
        models[i](one[i], d, 0.0);
        for (int c = 0; c < ReducedModelLanes::dimension; ++c) differing += dq[c][i] != d[c];
      }
    }
    CHECK(differing == 0);
  }
  Case c;
  c.model.type = ModelType::reduced;
  const ReducedModel circular = ReducedModel::from_case(c);
  c.orbit.eccentricity = 0.1;
  const ReducedModel two_sided = ReducedModel::from_case(c);
  c.model.spring = SpringLaw::tension_only;
  const ReducedModel tension_only = ReducedModel::from_case(c);
  CHECK_THROWS_AS(ReducedModelLanes({&two_sided, &circular, &two_sided, &two_sided}), std::invalid_argument);
  CHECK_THROWS_AS(ReducedModelLanes({&two_sided, &two_sided, &tension_only, &two_sided}), std::invalid_argument);
}
