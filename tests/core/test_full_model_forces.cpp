// The full model's force components (full_model_forces.hpp): the case keys they declare, and
// their switching functions, checked against the RHS itself: a slack or clamp function's root
// is where the RHS has a kink, a shadow function's root where it jumps.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <set>
#include <string>

#include "tether/case.hpp"
#include "tether/constants.hpp"
#include "tether/models/full_model.hpp"

using namespace tether;
using forces::Switch;

namespace {

template <class Keys>
void add(std::set<std::string>& to, const Keys& keys) {
  for (std::string_view k : keys) to.emplace(k);
}

// The value of one switching function along a path of states.
double switch_value(const FullModel& m, const State& x, Switch::Kind kind, int element) {
  for (const Switch& s : m.switches(x))
    if (s.kind == kind && s.element == element) return s.value;
  FAIL("no switch of kind " << static_cast<int>(kind) << " for element " << element);
  return 0.0;
}

// Root of the switch along path(s) in [lo, hi] (it changes sign there), by bisection to 1e-12.
double switch_root(const FullModel& m, const std::function<State(double)>& path, Switch::Kind kind, int element,
                   double lo, double hi) {
  const double f_lo = switch_value(m, path(lo), kind, element);
  REQUIRE(f_lo * switch_value(m, path(hi), kind, element) < 0.0);
  for (int i = 0; i < 200 && hi - lo > 1e-12 * std::max(1.0, std::abs(hi)); ++i) {
    const double mid = 0.5 * (lo + hi);
    (switch_value(m, path(mid), kind, element) * f_lo > 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// One component of the RHS along the path.
double rate(const FullModel& m, const State& x, Eigen::Index component) {
  State dxdt(x.size());
  m(x, dxdt, 0.0);
  return dxdt[component];
}

FullModel model_with(bool drag, bool solar_pressure, bool heating) {
  Case c;
  c.model.nodes = 6;
  c.environment.j2 = true;
  c.environment.drag = drag;
  c.environment.solar_pressure = solar_pressure;
  c.environment.heating = heating;
  return FullModel::from_case(c);
}

}  // namespace

TEST_CASE("full model: the components' keys are case keys and cover every key the model reads", "[full][forces]") {
  std::set<std::string> claimed;
  add(claimed, FullModel::keys);
  add(claimed, forces::Gravity::keys);
  add(claimed, forces::Tension::keys);
  add(claimed, forces::Drag::keys);
  add(claimed, forces::Sunlight::keys);
  add(claimed, forces::SolarPressure::keys);
  add(claimed, forces::Heating::keys);
  for (const std::string& k : claimed) {
    INFO(k);
    CHECK(find_key(k) != nullptr);
  }
  // Every key of the physical sections configures the full model, so each must be claimed.
  for (const KeySpec& k : case_keys()) {
    if (k.section != "orbit" && k.section != "tether" && k.section != "satellites" && k.section != "environment")
      continue;
    INFO(k.section + "." + k.name);
    CHECK(claimed.count(k.section + "." + k.name) == 1);
  }
}

TEST_CASE("full model: a segment's slack switch vanishes where the RHS has its kink", "[full][forces]") {
  // Segment j's length is moved through its natural length by sliding node j along it; the
  // tension P = EA (η − 1)/… switches on at η = 1, so the acceleration of node j is continuous
  // with a kink of slope EA/(ℓ_e m_j) there, and smooth (second difference ~ 0) elsewhere.
  const FullModel m = model_with(false, false, false);
  const State x0 = m.initial_state(0.0, 0.0);
  for (int j : {1, 3, 7}) {
    const Vec3 d = m.relative_position(x0, j) - (j > 1 ? m.relative_position(x0, j - 1) : Vec3::Zero());
    const Vec3 u = d.normalized();
    const double stretch = d.norm() - m.natural_length(j);  // > 0 at the equilibrium
    REQUIRE(stretch > 0.0);
    const auto path = [&](double s) {
      State x = x0;
      x.segment<3>(FullModel::position_index(j)) -= s * u;
      return x;
    };
    const double root = switch_root(m, path, Switch::Kind::slack, j, 0.0, 2.0 * stretch);
    CHECK(root == Approx(stretch).epsilon(1e-6));  // η = 1 where the segment is its natural length
    const double h = 1e-3 * stretch;
    const Eigen::Index a = m.velocity_index(j);  // node j's acceleration along the segment
    const auto along = [&](double s) {
      State dxdt(x0.size());
      m(path(s), dxdt, 0.0);
      return u.dot(dxdt.segment<3>(a));
    };
    const auto second_difference = [&](double s) { return along(s + h) - 2.0 * along(s) + along(s - h); };
    const double kink = m.parameters().axial_stiffness / m.natural_length(j) / m.node_mass(j) * h;
    INFO("segment " << j << ": kink " << kink);
    CHECK(std::abs(second_difference(root)) == Approx(kink).epsilon(0.05));
    CHECK(std::abs(second_difference(root + 10.0 * h)) < 1e-3 * kink);
    CHECK(std::abs(second_difference(root - 10.0 * h)) < 1e-3 * kink);
  }
}

TEST_CASE("full model: a stretching segment's tension jumps where its slack switch vanishes", "[full][forces]") {
  // The same path, with node j moving away from node j − 1 at w = 0.1 m/s: at η = 1 the
  // damping term switches on at once, P = EA α_d ℓ̇/ℓ_e (a snap), so the acceleration of node j
  // jumps by EA α_d w/(ℓ_e m_j); the clamp function stays positive, α_d w/ℓ_e, through it.
  const FullModel m = model_with(false, false, false);
  const double w = 0.1;
  for (int j : {2, 7}) {
    State x0 = m.initial_state(0.0, 0.0);
    const Vec3 d = m.relative_position(x0, j) - m.relative_position(x0, j - 1);
    const Vec3 u = d.normalized();
    x0.segment<3>(m.velocity_index(j)) += w * u;
    const double stretch = d.norm() - m.natural_length(j);
    const auto path = [&](double s) {
      State x = x0;
      x.segment<3>(FullModel::position_index(j)) -= s * u;
      return x;
    };
    const double root = switch_root(m, path, Switch::Kind::slack, j, 0.0, 2.0 * stretch);
    CHECK(switch_value(m, path(root), Switch::Kind::clamp, j) ==
          Approx(m.parameters().damping * w / m.natural_length(j)).epsilon(1e-3));
    const auto along = [&](double s) {
      State dxdt(x0.size());
      m(path(s), dxdt, 0.0);
      return u.dot(dxdt.segment<3>(m.velocity_index(j)));
    };
    const double expected = m.parameters().axial_stiffness * m.parameters().damping * w / m.natural_length(j) / m.node_mass(j);
    const double h = 1e-6 * stretch;
    INFO("segment " << j << ": expected jump " << expected);
    CHECK(along(root + h) - along(root - h) == Approx(expected).epsilon(1e-3));  // slack side minus taut: + P/m
  }
}

TEST_CASE("full model: the shadow switches vanish where the RHS jumps", "[full][forces]") {
  // M is slid along its velocity near the shadow's edge (e_sun = +X, the orbit in the XY plane:
  // the cylinder's edge is at |Y| = R_E on the dark side). A segment's heating rate jumps by
  // its solar input where its centre's shadow function vanishes, and M's acceleration by its
  // plate's pressure where M's does; a jump stays as h → 0, a slope goes with it.
  const FullModel m = model_with(false, true, true);
  State x0 = m.initial_state(0.0, 0.0);
  const double re = constants::earth_radius, r = m.mother_position(x0).norm();
  const Vec3 rM(-std::sqrt(r * r - re * re), re, 0.0), v_hat(0.0, -1.0, 0.0);  // moving into the shadow
  x0.segment<3>(0) = rM;  // the tether keeps its relative state: it hangs along the old vertical
  const auto path = [&](double s) {
    State x = x0;
    x.segment<3>(0) += s * v_hat;
    return x;
  };
  const auto check_jump = [&](Switch::Kind kind, int element, Eigen::Index component) {
    const double root = switch_root(m, path, kind, element, -2e4, 2e4);
    const auto jump = [&](double s, double h) { return rate(m, path(s + h), component) - rate(m, path(s - h), component); };
    const double big = jump(root, 1e-6), small = jump(root, 1e-8);
    INFO("switch " << static_cast<int>(kind) << " element " << element << " at s = " << root << ": jump " << big);
    CHECK(big != 0.0);
    CHECK(small == Approx(big).epsilon(0.02));               // a jump, not a slope
    CHECK(std::abs(jump(root + 1.0, 1e-8)) < 1e-3 * std::abs(big));  // smooth away from the root
  };
  for (int k : {1, 4, 7}) check_jump(Switch::Kind::segment_shadow, k, m.temperature_index(k));
  check_jump(Switch::Kind::node_shadow, 0, m.velocity_index(0));
  check_jump(Switch::Kind::node_shadow, m.node_count() - 1, m.velocity_index(m.node_count() - 1));
}

TEST_CASE("full model: which switching functions are declared follows the switches", "[full][forces]") {
  const auto count = [](const FullModel& m, Switch::Kind kind) {
    const auto s = m.switches(m.initial_state(0.0, 0.0));
    return std::count_if(s.begin(), s.end(), [&](const Switch& w) { return w.kind == kind; });
  };
  const FullModel ideal = model_with(false, false, false), heated = model_with(true, false, true),
                  lit = model_with(false, true, false);
  CHECK(count(ideal, Switch::Kind::slack) == 7);
  CHECK(count(ideal, Switch::Kind::clamp) == 7);
  CHECK(count(ideal, Switch::Kind::segment_shadow) == 0);
  CHECK(count(heated, Switch::Kind::segment_shadow) == 7);
  CHECK(count(heated, Switch::Kind::node_shadow) == 0);
  CHECK(count(lit, Switch::Kind::segment_shadow) == 7);
  CHECK(count(lit, Switch::Kind::node_shadow) == 2);
}
