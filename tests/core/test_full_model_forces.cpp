// The full model's force components (full_model_forces.hpp): the case keys they declare, checked
// against the RHS (a key a component does not list must not move its forces), and their
// switching functions, checked against the RHS itself: a slack function's root is where the RHS
// has a kink, or a jump for a stretching segment; a shadow function's root is where it jumps.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <string_view>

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

Case case_with(bool drag, bool solar_pressure, bool heating) {
  Case c;
  c.model.nodes = 6;
  c.environment.j2 = true;
  c.environment.drag = drag;
  c.environment.solar_pressure = solar_pressure;
  c.environment.heating = heating;
  return c;
}

FullModel model_with(bool drag, bool solar_pressure, bool heating) {
  return FullModel::from_case(case_with(drag, solar_pressure, heating));
}

State rhs(const FullModel& m, const State& x) {
  State dxdt(x.size());
  m(x, dxdt, 0.0);
  return dxdt;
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

TEST_CASE("full model: a key that a component does not list leaves its forces unchanged", "[full][forces]") {
  // One optional component on at a time (point gravity and the tension always are), at one
  // state: stretching, librating, 250 K warm, lit, at 350 km. Every real key of the physical
  // sections is changed by 10% (from 0: to 0.1); the RHS at that state must move for the keys
  // the component or the tension lists, and for no other key but the model's own.
  struct Component {
    const char* name;
    bool j2, drag, solar_pressure, heating;
    std::set<std::string> keys;
  };
  std::set<std::string> always, none;
  add(always, forces::Tension::keys);
  std::set<std::string> j2, drag, solar_pressure, heating;
  add(j2, forces::Gravity::keys);
  add(drag, forces::Drag::keys);
  add(solar_pressure, forces::SolarPressure::keys);
  add(heating, forces::Heating::keys);
  std::set<std::string> model_keys;
  add(model_keys, FullModel::keys);
  for (const Component& comp :
       {Component{"none", false, false, false, false, none}, Component{"J2", true, false, false, false, j2},
        Component{"drag", false, true, false, false, drag},
        Component{"solar pressure", false, false, true, false, solar_pressure},
        Component{"heating", false, false, false, true, heating}}) {
    Case base = case_with(comp.drag, comp.solar_pressure, comp.heating);
    base.environment.j2 = comp.j2;
    const FullModel m = FullModel::from_case(base);
    State x = m.initial_state(0.1, 1e-4);
    for (Eigen::Index i = m.velocity_index(1); i < m.velocity_index(0) + 3 * m.node_count(); ++i) x[i] += 1e-3 * std::sin(i);
    if (comp.heating) x.tail(m.segment_count()).setConstant(250.0);
    const State f0 = rhs(m, x);
    for (const KeySpec& k : case_keys()) {
      const std::string name = k.section + "." + k.name;
      if (k.kind != KeySpec::Kind::real || model_keys.count(name)) continue;
      if (k.section != "orbit" && k.section != "tether" && k.section != "satellites") continue;
      double v = 0.0;
      REQUIRE(parse_real(k.get(base), v));
      Case changed = base;
      set_case_value(changed, name, format_number(v == 0.0 ? 0.1 : 1.1 * v));
      const bool moved = rhs(FullModel::from_case(changed), x) != f0;
      INFO(comp.name << ": " << name);
      CHECK(moved == (comp.keys.count(name) + always.count(name) > 0));
    }
  }
}

TEST_CASE("full model: models of different sizes and switches alternate on one thread", "[full][forces]") {
  // The RHS's geometry and scratch are per thread and resized per call: interleaving two models
  // must give each the bits it gives alone.
  const FullModel a = model_with(true, true, true), b = FullModel::from_case(Case{});
  const State xa = a.initial_state(0.2, 1e-4), xb = b.initial_state(-0.1, 0.0);
  const State fa = rhs(a, xa), fb = rhs(b, xb);
  for (int i = 0; i < 3; ++i) {
    CHECK(rhs(b, xb) == fb);
    CHECK(rhs(a, xa) == fa);
    CHECK(a.tensions(xa).size() == a.segment_count());
  }
}

TEST_CASE("full model: a segment's slack switch vanishes where the RHS has its kink", "[full][forces]") {
  // Segment j's length is moved through its natural length by sliding node j along it; the
  // tension P = EA (η − 1) switches on at η = 1, so node j's acceleration relative to M is
  // continuous with a kink of slope EA/ℓ_e (1/m_j, + 1/m_M for j = 1, whose upper end is M)
  // there. Away from it the force is linear in s: the second difference is ~0 (the tether's
  // next segment turns by < 1e-3 rad, whence the 1e-4 tolerance on the kink).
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
    const double inverse_masses = 1.0 / m.node_mass(j) + (j == 1 ? 1.0 / m.node_mass(0) : 0.0);
    const double kink = m.parameters().axial_stiffness / m.natural_length(j) * inverse_masses * h;
    INFO("segment " << j << ": kink " << kink);
    CHECK(std::abs(second_difference(root)) == Approx(kink).epsilon(1e-4));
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
  // plate's pressure where M's does; a jump stays as h → 0, a slope goes with it. h = 1e-8 m is
  // 11 ulp of M's 6.4e6 m coordinates, exact here since e_sun = +X; gravity's slope over 2h adds
  // 0.4% to M's jump (6.8e-10 m/s²), within the 2%.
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
