// Relative equilibria of the full n-node model, linearised in the rotating frame.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <map>
#include <string>

#include "tether/analysis/equilibria.hpp"
#include "tether/constants.hpp"
#include "tether/models/full_equilibria.hpp"
#include "tether/models/reduced_model.hpp"

using namespace tether;
using analysis::StabilityType;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double pi = constants::pi;

struct FullEquilibrium {
  double pitch;
  State u;        // root of the static problem
  State x;        // rotating-frame state
  double rate;
  analysis::Linearisation lin;
};

std::string name_of(double th) {
  return std::abs(th) < pi / 4 ? "down" : std::abs(th) > 3 * pi / 4 ? "up" : th > 0 ? "along+" : "along-";
}

// The command's pipeline: the reduced model's four equilibria seed the static problem.
std::map<std::string, FullEquilibrium> full_equilibria(const Case& c) {
  Case rc = c;
  rc.model.type = ModelType::reduced;
  const ReducedModel reduced = ReducedModel::from_case(rc);
  std::vector<State> seeds;
  const FullModel model = FullModel::from_case(c);
  const FullStaticProblem problem(model);
  for (int k = 0; k < 16; ++k) {
    const double th = (k + 0.5) * 2 * pi / 16;
    State q = State::Zero(4);
    q[0] = c.tether.length * std::sin(th);
    q[2] = -c.tether.length * std::cos(th);
    for (const State& s : {q, reduced.initial_state(th, 0.0)}) {
      const analysis::Root r = analysis::newton_root(reduced, s, 0.0);
      if (r.status == analysis::Status::ok)
        seeds.push_back(problem.seed(reduced.pitch(r.state, 0), std::hypot(r.state[0], r.state[2]), model.equilibrium_rate()));
    }
  }
  analysis::NewtonOptions newton;
  newton.residual_tolerance = 64 * problem.rounding_scale();
  const auto found = analysis::find_relative_equilibria(problem, seeds, newton);
  REQUIRE(found.status == analysis::Status::ok);
  std::map<std::string, FullEquilibrium> out;
  for (const auto& e : found.equilibria) {
    const double th = model.pitch(e.system.to_inertial(e.state), 0.0);
    out[name_of(th)] = FullEquilibrium{th, e.root.state, e.state, e.system.rate(), e.linearisation};
  }
  return out;
}

// Period of the lowest-frequency oscillatory mode of the given kind [s].
double period_of(const FullModel& model, const FullEquilibrium& e, ModeKind kind) {
  double best = 0.0;
  for (Eigen::Index k = 0; k < e.lin.eigenvalues.size(); ++k) {
    const double w = e.lin.eigenvalues[k].imag();
    if (w <= e.lin.tolerance) continue;
    if (identify_mode(model, e.x, e.lin.eigenvectors.col(k)).kind != kind) continue;
    const double T = 2 * pi / w;
    best = std::max(best, T);
  }
  return best;
}

double reduced_period(const Case& c, int which) {
  Case rc = c;
  rc.model.type = ModelType::reduced;
  const ReducedModel m = ReducedModel::from_case(rc);
  const analysis::Root r = analysis::newton_root(m, m.initial_state(0.0, 0.0), 0.0);
  return analysis::linearise(m, r.state, 0.0).periods()[static_cast<std::size_t>(which)];
}

}  // namespace

TEST_CASE("full model: the rotating-frame Jacobian agrees with the shared finite difference",
          "[equilibria][full]") {
  Case c;
  c.model.nodes = 6;
  const FullModel model = FullModel::from_case(c);
  const RotatingFrame frame(model, model.equilibrium_rate());
  // The vertical equilibrium, then a generic moving state (exercising the damping terms).
  State x = frame.from_inertial(model.initial_state(0.0, 0.0));
  State moving = frame.from_inertial(model.initial_state(0.2, 3e-4));
  for (int i = 1; i < model.node_count(); ++i) moving[model.velocity_index(i) + 1] += 0.01 * i;
  for (const State& s : {x, moving}) {
    const Matrix analytic = frame.jacobian(s, 0.0);
    // scale 100: a step of ≈ 6e-4 m or m/s where a component is near zero. The tether is
    // linear in the velocities and smooth on the 1e3 m scale of a segment, so truncation is
    // negligible, and the RHS round-off ε·9 m/s² over the step is ≈ 2e-12.
    const Matrix fd = analysis::finite_difference_jacobian(frame, s, 0.0, 100.0);
    const double scale = analytic.lpNorm<Eigen::Infinity>();
    CHECK((analytic - fd).lpNorm<Eigen::Infinity>() <= 1e-8 * scale);
    // The gravity-gradient entries (~1e-6 1/s²) too, not just the tether's (~1e2 1/s²).
    CHECK(std::abs(analytic(model.velocity_index(model.node_count() - 1) + 1, FullModel::position_index(0) + 1) -
                   fd(model.velocity_index(model.node_count() - 1) + 1, FullModel::position_index(0) + 1)) <= 1e-10);
  }
}

TEST_CASE("full model: four relative equilibria; the vertical one matches the model's own solve",
          "[equilibria][full]") {
  Case c;
  c.tether.damping = 0.0;
  const FullModel model = FullModel::from_case(c);
  const FullStaticProblem problem(model);
  const auto eq = full_equilibria(c);
  REQUIRE(eq.size() == 4);
  for (const auto& [name, e] : eq) {
    // The static problem's root is an equilibrium of the true, tension-only RHS.
    const RotatingFrame frame(model, e.rate);
    State f(e.x.size());
    frame(e.x, f, 0.0);
    CHECK(f.lpNorm<Eigen::Infinity>() <= 64 * problem.rounding_scale());
    CHECK(problem.tensions(e.u).minCoeff() >= -1e-6);
  }
  const FullEquilibrium& down = eq.at("down");
  CHECK_THAT(down.rate, WithinRel(model.equilibrium_rate(), 1e-12));
  CHECK_THAT(down.x.segment<3>(FullModel::position_index(model.node_count() - 1)).norm(),
             WithinAbs(model.equilibrium_distance(), 1e-6));
  CHECK(down.lin.type == StabilityType::centre);
  CHECK(eq.at("up").lin.type == StabilityType::centre);
  // Along-orbit: zero tension, every node on M's circular orbit; a saddle.
  for (const std::string name : {"along+", "along-"}) {
    const FullEquilibrium& a = eq.at(name);
    CHECK(a.lin.type == StabilityType::saddle);
    CHECK(problem.tensions(a.u).cwiseAbs().maxCoeff() <= 1e-6);
    for (int i = 1; i < model.node_count(); ++i)
      CHECK_THAT((a.x.segment<3>(0) + a.x.segment<3>(3 * i)).norm(), WithinAbs(problem.mother_radius(), 1e-6));
    CHECK_THAT(a.pitch, WithinAbs((name == "along+" ? 1 : -1) * 1.57005, 1e-5));
  }
  // M's own orbit: six neutral modes, a defective zero pair (along-track drift) and ±iΩ twice.
  int orbit = 0, at_rate = 0;
  for (Eigen::Index k = 0; k < down.lin.eigenvalues.size(); ++k) {
    if (identify_mode(model, down.x, down.lin.eigenvectors.col(k)).kind != ModeKind::orbit) continue;
    ++orbit;
    if (std::abs(std::abs(down.lin.eigenvalues[k].imag()) - down.rate) < 1e-3 * down.rate) ++at_rate;
  }
  CHECK(orbit == 6);
  CHECK(at_rate == 4);
}

TEST_CASE("full model: with a near-massless tether the pitch and longitudinal periods match the reduced model",
          "[equilibria][full]") {
  Case c;
  c.tether.damping = 0.0;
  c.tether.linear_density = 1e-6;
  const FullModel model = FullModel::from_case(c);
  const auto eq = full_equilibria(c);
  const double pitch = period_of(model, eq.at("down"), ModeKind::pitch);
  const double longitudinal = period_of(model, eq.at("down"), ModeKind::longitudinal);
  WARN("near-massless tether: full pitch " << pitch << " s vs reduced " << reduced_period(c, 0) << " s; longitudinal "
                                           << longitudinal << " s vs reduced " << reduced_period(c, 1) << " s");
  CHECK_THAT(pitch, WithinRel(reduced_period(c, 0), 0.01));
  CHECK_THAT(longitudinal, WithinRel(reduced_period(c, 1), 0.01));
}

TEST_CASE("full model: the paper's 50 kg tether gives the quoted pitch and longitudinal periods",
          "[equilibria][full]") {
  Case c;  // the paper's case, α_d = 0.05 s
  const FullModel model = FullModel::from_case(c);
  const auto eq = full_equilibria(c);
  const FullEquilibrium& down = eq.at("down");
  CHECK(down.lin.type == StabilityType::centre_stable);  // the Kelvin-Voigt damping of stretching modes
  const double pitch = period_of(model, down, ModeKind::pitch);
  const double longitudinal = period_of(model, down, ModeKind::longitudinal);
  WARN("paper case: pitch " << pitch << " s (paper 3167.3), longitudinal " << longitudinal << " s (paper 89.7)");
  CHECK_THAT(longitudinal, WithinRel(89.7, 0.005));
  CHECK_THAT(pitch, WithinRel(3167.3, 0.001));
  // The tether's mass (m_tether/3 added to S) lengthens the longitudinal period beyond the
  // massless 2π/sqrt(k + n²) of the reduced model.
  CHECK(longitudinal > reduced_period(c, 1));
}

TEST_CASE("full model: the lowest frequencies converge as n grows", "[equilibria][full]") {
  Case c;
  c.tether.damping = 0.0;
  std::vector<double> pitch, longitudinal, string;
  for (int n : {5, 10, 20, 40}) {
    c.model.nodes = n;
    const FullModel model = FullModel::from_case(c);
    const auto eq = full_equilibria(c);
    pitch.push_back(period_of(model, eq.at("down"), ModeKind::pitch));
    longitudinal.push_back(period_of(model, eq.at("down"), ModeKind::longitudinal));
    string.push_back(period_of(model, eq.at("down"), ModeKind::lateral_in_plane));
    WARN("n = " << n << ": pitch " << pitch.back() << " s, longitudinal " << longitudinal.back()
                << " s, first in-plane string " << string.back() << " s");
  }
  // Successive differences shrink (a lumped-mass discretisation converges as 1/n²), down to
  // the 1e-9 level at which the pitch period, set by S and the tether's mass, stops changing.
  for (const auto* v : {&pitch, &longitudinal, &string}) {
    const auto& p = *v;
    const double floor = 1e-9 * p[3];
    CHECK(std::abs(p[3] - p[2]) <= std::max(std::abs(p[2] - p[1]), floor));
    CHECK(std::abs(p[2] - p[1]) <= std::max(std::abs(p[1] - p[0]), floor));
  }
  CHECK_THAT(longitudinal[3], WithinRel(longitudinal[2], 1e-3));
}
