// Rigid-dumbbell limit: the time-based form is the paper's ν-form, its Jacobian and
// invariant, and the reduced model with a very stiff tether tracks it (second method).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "tether/analysis/jacobian.hpp"
#include "tether/constants.hpp"
#include "tether/integrator.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/models/rigid_dumbbell.hpp"

using namespace tether;

namespace {
Case elliptic_case(double e) {
  Case c;
  c.orbit.eccentricity = e;
  return c;
}
}  // namespace

TEST_CASE("rigid dumbbell: the time-based RHS is the paper's equation in the true anomaly", "[dumbbell]") {
  // (1 + e cos ν) θ'' − 2 e sin ν (θ' + 1) + 3 sin θ cos θ = 0, with θ' = θ̇/ν̇ and
  // θ'' = (θ̈ − ν̈ θ')/ν̇² (chain rule), at random states.
  const RigidDumbbell model = RigidDumbbell::from_case(elliptic_case(0.3));
  const KeplerOrbit& orbit = model.parameters().orbit;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-3.1, 3.1), rate(-3e-3, 3e-3);
  for (int i = 0; i < 20; ++i) {
    State x(3);
    x << angle(rng), rate(rng), angle(rng);
    State dx(3);
    model(x, dx, 0.0);
    const double nu = x[2], e = orbit.e;
    const double d1 = x[1] / orbit.nu_dot(nu);
    const double d2 = (dx[1] - orbit.nu_ddot(nu) * d1) / std::pow(orbit.nu_dot(nu), 2);
    const double paper = (1 + e * std::cos(nu)) * d2 - 2 * e * std::sin(nu) * (d1 + 1) + 3 * std::sin(x[0]) * std::cos(x[0]);
    CHECK(std::abs(paper) < 1e-12);
    CHECK(dx[2] == orbit.nu_dot(nu));
    CHECK(model.pitch_derivative_in_anomaly(x, 0.0) == d1);
  }
}

TEST_CASE("rigid dumbbell: analytic Jacobian matches central differences", "[dumbbell][jacobian]") {
  for (double e : {0.0, 0.3625}) {
    const RigidDumbbell model = RigidDumbbell::from_case(elliptic_case(e));
    State x = model.initial_state(0.7, 4e-4);
    if (e > 0) x[2] = 2.1;
    const Matrix analytic = model.jacobian(x, 1234.0);
    const Matrix fd = analysis::finite_difference_jacobian(model, x, 1234.0, 1e-3);
    CHECK((analytic - fd).cwiseAbs().maxCoeff() < 1e-9 * analytic.cwiseAbs().maxCoeff());
  }
}

TEST_CASE("rigid dumbbell conserves its energy on a circular orbit", "[dumbbell][invariant]") {
  const RigidDumbbell model = RigidDumbbell::from_case(Case{});
  const State x0 = model.initial_state(1.2, 5e-4);
  IntegratorSettings s;
  s.rtol = s.atol = 1e-12;
  const double e0 = model.energy(x0);
  double worst = 0.0;
  integrate_observed(model, x0, 0.0, 5 * model.orbital_period(), 100.0, s, [&](double, const State& x) {
    worst = std::max(worst, std::abs(model.energy(x) - e0));
    return true;
  });
  CHECK(worst < 1e-9 * e0);
}

TEST_CASE("reduced model with a very stiff, short tether tracks the rigid dumbbell's pitch", "[dumbbell][reduced]") {
  // Second-method oracle. The reduced model differs from the dumbbell by its stretch (relative
  // 3 n² l m_S/EA ≈ 8e-4 for the paper's tether) and by the gravity-gradient terms of order
  // l/r0 ≈ 1.5e-3 that the dumbbell drops; both shift the pitch frequency, so the pitch
  // difference grows like (shift)·(phase). Shrinking both, l = 10 km → 1 km and EA ×100, must
  // shrink the difference accordingly. Three orbits at e = 0.1 from θ0 = 0.3.
  const double e = 0.1;
  Case c = elliptic_case(e);
  const RigidDumbbell dumbbell = RigidDumbbell::from_case(c);
  const double T = dumbbell.orbital_period();
  IntegratorSettings s;
  s.rtol = s.atol = 1e-11;
  std::vector<double> rigid;
  integrate_observed(dumbbell, dumbbell.initial_state(0.3, 0.0), 0.0, 3 * T, T / 50, s, [&](double t, const State& x) {
    rigid.push_back(dumbbell.pitch(x, t));
    return true;
  });
  std::vector<double> deviation;
  for (const auto& [length, factor] : {std::pair{10e3, 1.0}, std::pair{1e3, 100.0}}) {
    c.tether.length = length;
    c.tether.youngs_modulus = 50e9 * factor;
    const ReducedModel reduced = ReducedModel::from_case(c);
    double worst = 0.0;
    std::size_t k = 0;
    integrate_observed(reduced, reduced.initial_state(0.3, 0.0), 0.0, 3 * T, T / 50, s, [&](double t, const State& x) {
      worst = std::max(worst, std::abs(reduced.pitch(x, t) - rigid[k++]));
      return true;
    });
    deviation.push_back(worst);
  }
  INFO("max |θ_reduced − θ_dumbbell| over 3 orbits: paper tether " << deviation[0] << " rad, l/10 and EA×100 "
                                                                   << deviation[1] << " rad");
  CHECK(deviation[0] < 0.03);                // paper tether: within ~10% of the 0.3 rad amplitude
  CHECK(deviation[1] < 2e-3);                // the limit: l/r0 ≈ 1.5e-4 and stretch ≈ 8e-7
  CHECK(deviation[1] < deviation[0] / 5.0);  // and it is approached
}
