// The space environment inside the full lumped-mass model: invariants, the re-entry stop,
// and the paper's Figs. 12-13 amplitudes (physics.md §8).
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "tether/constants.hpp"
#include "tether/environment/atmosphere.hpp"
#include "tether/environment/gravity.hpp"
#include "tether/environment/heating.hpp"
#include "tether/environment/solar.hpp"
#include "tether/integrator.hpp"
#include "tether/models/full_model.hpp"
#include "tether/settings.hpp"

using namespace tether;

namespace {

struct Amplitudes {
  double lateral, longitudinal;
};

// Max |lateral| and max |longitudinal| of S over the run (the paper quotes amplitudes from
// the same start: the ideal relative equilibrium, then one perturbation switched on).
Amplitudes amplitudes(const Case& c) {
  const FullModel model = FullModel::from_case(c);
  Amplitudes a{0.0, 0.0};
  integrate_observed(model, model.initial_state(0.0, 0.0), 0.0, c.output.duration, 2.0, integrator_settings(c),
                     [&](double t, const State& x) {
                       a.lateral = std::max(a.lateral, std::abs(model.lateral(x, t)));
                       a.longitudinal = std::max(a.longitudinal, std::abs(model.longitudinal(x, t)));
                       return true;
                     });
  return a;
}

}  // namespace

namespace {
// What the calls of reference_rhs exercised, counted only where the model's switches use it,
// so that the test below can require every branch of the model.
struct Coverage {
  int slack = 0, zero_length = 0, pushing = 0;
  int partly_shadowed = 0;    // calls with sunlight used and both lit and dark segments
  int satellites_differ = 0;  // calls with solar pressure and one satellite in shadow
};

// The model's RHS written the plain way, one node or segment at a time with the scalar
// kernels (as it was before the vectorised passes): the second method for the test below.
State reference_rhs(const FullModel& m, const State& x, Coverage& seen) {
  namespace env = environment;
  const FullModel::Parameters& p = m.parameters();
  const FullModel::Environment& e = m.environment();
  const env::HeatingCoefficients heat(e.thermal, e.solar_flux, e.earth_temperature);
  const int N = m.node_count();
  State dxdt = State::Zero(x.size());
  std::vector<Vec3> force(N, Vec3::Zero());
  const Vec3 rM = m.mother_position(x), vM = m.mother_velocity(x);
  const auto rel = [&](int i) { return i ? m.relative_position(x, i) : Vec3::Zero(); };
  const auto rel_v = [&](int i) { return i ? m.relative_velocity(x, i) : Vec3::Zero(); };
  int lit_segments = 0, dark_segments = 0;
  for (int j = 1; j < N; ++j) {
    const Vec3 d = rel(j) - rel(j - 1), dv = rel_v(j) - rel_v(j - 1);
    const double ell = d.norm(), natural = m.natural_length(x, j), strain = ell / natural - 1.0;
    const double kelvin_voigt = p.axial_stiffness * (strain + p.damping * d.dot(dv) / (ell * natural));
    const double P = strain > 0.0 ? std::max(0.0, kelvin_voigt) : 0.0;
    seen.slack += strain <= 0.0;
    seen.zero_length += ell == 0.0;
    seen.pushing += strain > 0.0 && kelvin_voigt < 0.0;
    if (P > 0.0) {
      force[j - 1] += P / ell * d;
      force[j] -= P / ell * d;
    }
    const Vec3 centre = rM + 0.5 * (rel(j - 1) + rel(j));
    const bool lit = !env::in_shadow(centre, e.sun_direction, p.earth_radius);
    (lit ? lit_segments : dark_segments) += 1;
    const double projected = lit ? env::sunlit_projected_length(d, e.sun_direction) : 0.0;
    if (e.solar_pressure && lit) {
      const Vec3 f = env::solar_pressure_element(e.solar_pressure_constant, e.tether_reflectivity, e.thermal.diameter,
                                                 d, e.sun_direction);
      force[j - 1] += 0.5 * f;
      force[j] += 0.5 * f;
    }
    if (e.heating) {
      const double T = x[m.temperature_index(j)];
      const double absorbed = heat.solar * projected + env::earth_ir_power(heat.earth_ir, ell, env::view_factor(centre, p.earth_radius));
      dxdt[m.temperature_index(j)] = (absorbed - env::emitted_power(heat.emission, T, ell)) /
                                     (e.thermal.heat_capacity * p.linear_density * m.natural_length(j));
    }
  }
  seen.partly_shadowed += (e.solar_pressure || e.heating) && lit_segments > 0 && dark_segments > 0;
  seen.satellites_differ += e.solar_pressure && env::in_shadow(rM, e.sun_direction, p.earth_radius) !=
                                                    env::in_shadow(rM + rel(N - 1), e.sun_direction, p.earth_radius);
  Vec3 aM = Vec3::Zero();
  for (int i = 0; i < N; ++i) {
    const Vec3 r = rM + rel(i), v = vM + rel_v(i);
    const bool satellite = i == 0 || i == N - 1;
    Vec3 a = env::point_mass_acceleration(r, p.mu);
    if (e.j2) a += env::j2_acceleration(r, p.mu, p.earth_radius, e.j2_coefficient, e.spin_axis);
    if (e.drag) {
      const double area = i == 0 ? e.mother_area : i == N - 1 ? e.sub_area : e.thermal.diameter * p.length / p.beads;
      const double cd = satellite ? e.satellite_drag_coefficient : e.tether_drag_coefficient;
      force[i] += env::drag_force(env::co_rotating_wind_velocity(r, v, e.earth_rotation, e.spin_axis),
                                  e.atmosphere.density(r.norm() - p.earth_radius), cd, area);
    }
    if (e.solar_pressure && satellite && !env::in_shadow(r, e.sun_direction, p.earth_radius)) {
      force[i] += env::solar_pressure_plate(e.solar_pressure_constant, e.satellite_reflectivity,
                                            i ? e.sub_sun_area : e.mother_sun_area, e.sun_direction);
    }
    a += force[i] / m.node_mass(i);
    if (i == 0) aM = a;
    dxdt.segment<3>(m.velocity_index(i)) = i ? Vec3(a - aM) : a;
    dxdt.segment<3>(FullModel::position_index(i)) = i ? rel_v(i) : vM;
  }
  return dxdt;
}
}  // namespace

TEST_CASE("the vectorised RHS equals a plain node-by-node RHS for every combination of perturbations",
          "[environment][rhs]") {
  // Oracle: reference_rhs above, the same physics from the scalar kernels. The two differ only
  // in rounding (shared or reordered divisions, FMA): 1e-12 of each block's scale, plus 1e-14
  // m/s² for the relative accelerations, which both get as a_i − a_M from |g| ≈ 9 m/s² terms
  // (a few ulps of 9 is 2e-15).
  // The state is tilted out of the orbit plane and its velocities perturbed, with a slack and
  // a fast-shortening taut segment (Kelvin-Voigt P < 0, clamped to 0), and the same state
  // with a zero-length segment, so that every branch matters. The largest relative
  // acceleration of the first state is a few m/s² (a 3 m stretch), so its tolerance is a few
  // 1e-12 m/s², below 1e-5 of the solar pressure on a bead. The Sun puts the tether in
  // sunlight, in shadow and across the shadow's edge, and once lies out of the orbit plane,
  // so that all three axes of the model's Sun frame matter. The 16 switch combinations run
  // back to back per size, all on first, and the pitch differs between calls, so models of one
  // size but other switches reuse the RHS's thread-local scratch on new geometry; the sizes
  // 5, 7, 5 grow and shrink it.
  const auto in_plane = [](double degrees) {
    const double g = degrees * constants::pi / 180.0;
    return Vec3(std::cos(g), std::sin(g), 0.0);
  };
  const Vec3 suns[] = {in_plane(90.0), in_plane(225.0), in_plane(341.5), Vec3(0.6, -0.2, 0.3).normalized()};
  Coverage seen;
  const auto check = [&](const FullModel& m, const State& x) {
    State dxdt(x.size());
    m(x, dxdt, 0.0);
    const State expected = reference_rhs(m, x, seen);
    REQUIRE(dxdt.allFinite());
    const Eigen::Index n3 = 3 * m.node_count();
    // Blocks: v_M, relative velocities, a_M, relative accelerations, temperature rates.
    for (const auto& [start, size] :
         {std::pair{Eigen::Index{0}, Eigen::Index{3}}, std::pair{Eigen::Index{3}, n3 - 3},
          std::pair{n3, Eigen::Index{3}}, std::pair{n3 + 3, n3 - 3}, std::pair{2 * n3, x.size() - 2 * n3}}) {
      if (size == 0) continue;
      const double scale = expected.segment(start, size).cwiseAbs().maxCoeff();
      CHECK((dxdt.segment(start, size) - expected.segment(start, size)).cwiseAbs().maxCoeff() <= 1e-12 * scale + 1e-14);
    }
  };
  for (const int beads : {5, 7, 5}) {
    for (int flags = 15; flags >= 0; --flags) {
      for (const Vec3& sun : suns) {
        Case c;
        c.environment = {(flags & 1) != 0, (flags & 2) != 0, (flags & 4) != 0, (flags & 8) != 0};
        c.model.nodes = beads;
        c.satellites.drag_coefficient = 2.6;  // unlike the tether's 2.2, so a swap shows
        FullModel::Environment env = FullModel::Environment::from_case(c);
        env.sun_direction = sun;
        const FullModel m(FullModel::from_case(c).parameters(), env);
        State x = m.initial_state(0.3 + 0.01 * flags, 2e-3);
        for (int i = 1; i < m.node_count(); ++i) {
          x.segment<3>(FullModel::position_index(i)) += Vec3(0.0, 0.0, 40.0 * i);  // out of plane
          x.segment<3>(m.velocity_index(i)) += Vec3(std::sin(i), std::cos(3.0 * i), std::sin(2.0 * i));
        }
        x.segment<3>(FullModel::position_index(2)) *= 0.999;  // segment 2 slack, segment 3 stretched 3 m
        const int sub = m.node_count() - 1;                    // the last segment, S's, shortening at 40 m/s
        const Vec3 down = m.relative_position(x, sub) - m.relative_position(x, sub - 1);
        x.segment<3>(m.velocity_index(sub)) -= 40.0 * down.normalized();
        if (c.environment.heating) x.tail(m.segment_count()).setLinSpaced(200.0, 320.0);
        INFO("beads " << beads << ", flags " << flags << ", e_sun " << sun.transpose());
        check(m, x);
        State collapsed = x;  // segment 4 of zero length
        collapsed.segment<3>(FullModel::position_index(4)) = x.segment<3>(FullModel::position_index(3));
        check(m, collapsed);
      }
    }
  }
  INFO("slack " << seen.slack << ", zero length " << seen.zero_length << ", pushing " << seen.pushing
                << ", partly shadowed " << seen.partly_shadowed << ", satellites differ " << seen.satellites_differ);
  CHECK(seen.slack > 0);
  CHECK(seen.zero_length > 0);
  CHECK(seen.pushing > 0);
  CHECK(seen.partly_shadowed > 0);
  CHECK(seen.satellites_differ > 0);
}

TEST_CASE("gravity coefficients equal point mass plus J2", "[environment][gravity]") {
  const Vec3 k(0.0, std::sin(0.26), std::cos(0.26));
  for (const Vec3& r : {Vec3(6.7e6, 1e5, -3e5), Vec3(-2e6, 4e6, 5e6), Vec3(0, 0, 7e6)}) {
    const double inv_r = 1.0 / r.norm();
    const environment::GravityCoefficients with =
        environment::gravity_coefficients(inv_r, r.dot(k), constants::mu_earth, constants::earth_radius, constants::j2,
                                          true);
    const environment::GravityCoefficients without =
        environment::gravity_coefficients(inv_r, r.dot(k), constants::mu_earth, constants::earth_radius, constants::j2,
                                          false);
    const Vec3 point = environment::point_mass_acceleration(r, constants::mu_earth);
    const Vec3 sum = point + environment::j2_acceleration(r, constants::mu_earth, constants::earth_radius,
                                                          constants::j2, k);
    CHECK((with.radial * r + with.axial * k - sum).norm() < 1e-15 * sum.norm() * 4);  // a few ulps: reassociated
    CHECK((without.radial * r - point).norm() < 1e-15 * point.norm() * 4);
    CHECK(without.axial == 0.0);
  }
}

TEST_CASE("with J2 the full model still conserves energy", "[environment][invariant]") {
  Case c;
  c.environment.j2 = true;
  c.tether.damping = 0.0;
  c.initial.pitch_rate = 5e-4;
  c.integrator.rtol = c.integrator.atol = 1e-12;
  const FullModel model = FullModel::from_case(c);
  const State x0 = model.initial_state(0.0, c.initial.pitch_rate);
  const State x1 = integrate_observed(model, x0, 0.0, 10980.0, 10980.0, integrator_settings(c),
                                      [](double, const State&) { return true; });
  const auto e0 = model.energy(x0), e1 = model.energy(x1);
  // Same floor and tolerance as the ideal model's invariant test (tests/core): 1e-12 |E|.
  const double change = (e1.orbit - e0.orbit) + (e1.internal - e0.internal);
  INFO("ΔE = " << change << " J of " << std::abs(e0.orbit + e0.internal));
  CHECK(std::abs(change) < 1e-12 * std::abs(e0.orbit + e0.internal));
}

TEST_CASE("a node below 100 km stops the run with a clear message", "[environment][drag]") {
  Case c;
  c.environment.drag = true;
  c.orbit.perigee_altitude = 150e3;
  const FullModel model = FullModel::from_case(c);
  State x = model.initial_state(0.0, 0.0);
  // Send the whole system down at 1 km/s: the tether's far end (10 km below M) crosses 100 km first.
  const Vec3 down = -model.mother_position(x).normalized();
  x.segment<3>(model.velocity_index(0)) += 1000.0 * down;
  try {
    integrate_observed(model, x, 0.0, 200.0, 1.0, integrator_settings(c), [](double, const State&) { return true; });
    FAIL("expected the run to stop");
  } catch (const IntegrationError& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(what.find("below the 100 km floor") != std::string::npos);
    CHECK(what.find("node 21") != std::string::npos);  // S, the lowest node
    CHECK(e.time() == Approx(40.0).margin(2.0));        // (150 − 10 − 100) km at 1 km/s
  }
}

TEST_CASE("Figs. 12-13: each perturbation alone, against the paper", "[environment][paper]") {
  // Paper §4.2: lateral amplitudes of S 17.09 (J2), 2.07 (drag), 0.20 (solar pressure) and
  // 36.58 m (heating). Table 1 is lost (physics.md §5), so the target is a factor of 2 and
  // the ordering; results/REPRODUCTION.md records the measured values and the reasons.
  const std::map<std::string, double> paper{
      {"j2", 17.09}, {"drag", 2.07}, {"solar_pressure", 0.20}, {"heating", 36.58}};
  std::map<std::string, Amplitudes> ours;
  for (const auto& [name, target] : paper) {
    Case c;
    set_case_value(c, "environment." + name, "true");
    c.output.duration = 10980.0;  // two orbits, the paper's span for Figs. 3-13
    ours[name] = amplitudes(c);
    INFO(name << ": lateral " << ours[name].lateral << " m (paper " << target << " m), longitudinal "
              << ours[name].longitudinal << " m");
    CHECK(ours[name].lateral > target / 2);
    CHECK(ours[name].lateral < target * 2);
  }
  CHECK(ours["heating"].lateral > ours["j2"].lateral);
  CHECK(ours["j2"].lateral > ours["drag"].lateral);
  CHECK(ours["drag"].lateral > ours["solar_pressure"].lateral);
}
