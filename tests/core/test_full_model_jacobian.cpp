// The full model's exact Jacobian against the model's own RHS, differenced: central
// differences with one Richardson extrapolation, at 64 states over all 16 switch combinations,
// block by block; its sparsity pattern checked both ways; J·V against the sparse J.
//
// The environment's strengths are exaggerated here (J2 ×50, air density ×1e4, solar pressure
// ×1e7), and in odd switch sets M weighs 5 t instead of 1000 t. Every Jacobian term is linear
// in its constant (and in 1/m), so the formulas under test are the same, and each term becomes
// large enough to be resolved in the blocks it shares with the tension (at the real strengths
// solar pressure is 1e-10 of the tension's stiffness, and M's coupling to the tether, ∝ 1/m_M,
// is below the differences' rounding error).
#include <catch2/catch.hpp>
#include <array>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "tether/constants.hpp"
#include "tether/environment/solar.hpp"
#include "tether/models/full_model.hpp"

using namespace tether;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

FullModel strong_model(int beads, double e, unsigned switches, const Vec3& sun) {
  Case c;
  c.model.nodes = beads;
  if (switches % 2) c.satellites.mother_mass = 5e3;
  c.orbit.eccentricity = e;
  FullModel base = FullModel::from_case(c);
  FullModel::Environment env = FullModel::Environment::from_case(c);
  env.j2 = switches & 1u;
  env.drag = switches & 2u;
  env.solar_pressure = switches & 4u;
  env.heating = switches & 8u;
  env.j2_coefficient *= 50.0;
  env.atmosphere.rho_r *= 1e4;
  env.solar_pressure_constant *= 1e7;
  env.sun_direction = sun;
  return FullModel(base.parameters(), env);
}

// Lit (true) or dark per segment centre and per satellite: the shadow's jump is an event, so
// a difference stencil must not cross it.
std::vector<bool> lighting(const FullModel& m, const State& x) {
  const Vec3 rM = m.mother_position(x), sun = m.environment().sun_direction;
  const double re = m.parameters().earth_radius;
  std::vector<bool> lit;
  const auto node = [&](int i) { return i ? Vec3(rM + m.relative_position(x, i)) : rM; };
  for (int j = 1; j < m.node_count(); ++j) lit.push_back(!environment::in_shadow(0.5 * (node(j - 1) + node(j)), sun, re));
  lit.push_back(!environment::in_shadow(node(0), sun, re));
  lit.push_back(!environment::in_shadow(node(m.node_count() - 1), sun, re));
  return lit;
}

// Each segment's branch: taut, or slack (η ≤ 1 or Kelvin-Voigt P ≤ 0). A stencil must not cross it.
std::vector<bool> taut(const FullModel& m, const State& x) {
  const Eigen::VectorXd P = m.tensions(x);
  std::vector<bool> t;
  for (Eigen::Index j = 0; j < P.size(); ++j) t.push_back(P[j] > 0.0);
  return t;
}

struct Difference {
  Matrix jacobian;  // Richardson-extrapolated central differences
  Eigen::VectorXd step;  // h per column
};

// R = (4 D(h/2) − D(h))/3 with D(h) = [f(x + h e_j) − f(x − h e_j)]/(2h): error O(h⁴), and
// rounding error ≤ 3δ/h for a per-evaluation rounding error δ.
Difference richardson(const FullModel& m, const State& x) {
  const Eigen::Index n = x.size();
  const int N = m.node_count();
  Difference out{Matrix(n, n), Eigen::VectorXd(n)};
  const std::vector<bool> lit0 = lighting(m, x), taut0 = taut(m, x);
  State xp(n), fp(n), fm(n);
  const auto central = [&](Eigen::Index j, double h) {
    xp = x;
    xp[j] = x[j] + h;
    m(xp, fp, 0.0);
    const double up = xp[j];
    xp[j] = x[j] - h;
    m(xp, fm, 0.0);
    return State((fp - fm) / (up - xp[j]));
  };
  const auto stencil_keeps_branches = [&](Eigen::Index j, double h) {
    for (double s : {-h, -0.5 * h, 0.5 * h, h}) {
      xp = x;
      xp[j] += s;
      if (lighting(m, xp) != lit0 || taut(m, xp) != taut0) return false;
    }
    return true;
  };
  for (Eigen::Index j = 0; j < n; ++j) {
    std::vector<double> candidates;
    if (j < 3 && !m.environment().drag) candidates = {1e4, 1e3, 300.0, 100.0, 30.0, 10.0};  // r_M [m]: ≪ r
    else if (j < 3) candidates = {1e3, 300.0, 100.0, 30.0, 10.0};  // ... and ≪ the 50 km scale height
    else if (j < 3 * N) candidates = {1e-2, 1e-3};                  // ρ_i [m]
    else if (j < 3 * N + 3) candidates = {10.0};                    // v_M [m/s]
    else if (j < 6 * N) candidates = {0.1, 1e-2};                   // ρ̇_i [m/s]
    else candidates = {0.1};                                        // T_j [K]
    double h = 0.0;
    for (double c : candidates) {
      if (stencil_keeps_branches(j, c)) {
        h = c;
        break;
      }
    }
    INFO("column " << j << ": every candidate step crosses a switching surface");
    REQUIRE(h > 0.0);
    out.jacobian.col(j) = (4.0 * central(j, 0.5 * h) - central(j, h)) / 3.0;
    out.step[j] = h;
  }
  return out;
}

// Row groups and column groups: each node's position (3), velocity (3), each temperature (1).
std::vector<std::pair<Eigen::Index, Eigen::Index>> groups(const FullModel& m) {
  std::vector<std::pair<Eigen::Index, Eigen::Index>> g;
  for (int i = 0; i < m.node_count(); ++i) g.emplace_back(FullModel::position_index(i), 3);
  for (int i = 0; i < m.node_count(); ++i) g.emplace_back(m.velocity_index(i), 3);
  if (m.environment().heating)
    for (int j = 1; j <= m.segment_count(); ++j) g.emplace_back(m.temperature_index(j), 1);
  return g;
}

// Rounding scale δ of each RHS component: every acceleration is a sum of gravity (~μ/r² =
// 9 m/s²), the tensions and the other forces, formed absolute before M's is subtracted; ṙ = v
// from its own magnitude.
Eigen::VectorXd rounding(const FullModel& m, const State& x) {
  State f(x.size());
  m(x, f, 0.0);
  Eigen::VectorXd d = 4.0 * eps * f.cwiseAbs();
  const double g = m.parameters().mu / m.mother_position(x).squaredNorm();
  const Eigen::VectorXd P = m.tensions(x);
  const Vec3 a0 = f.segment<3>(m.velocity_index(0));
  for (int i = 0; i < m.node_count(); ++i) {
    const Vec3 absolute = i ? Vec3(f.segment<3>(m.velocity_index(i)) + a0) : a0;
    const double pulls = ((i ? P[i - 1] : 0.0) + (i < m.segment_count() ? P[i] : 0.0)) / m.node_mass(i);
    d.segment<3>(m.velocity_index(i)).setConstant(8.0 * eps * (g + absolute.norm() + pulls + a0.norm()));
  }
  // Ṫ is a difference of heat flows, each below 1 K/s here: round-off on that scale.
  if (m.environment().heating) d.tail(m.segment_count()).array() = 8.0 * eps * (f.tail(m.segment_count()).array().abs() + 1.0);
  return d;
}

struct States {
  std::vector<State> x;
  std::vector<std::string> label;
};

// Four states per model: a tilted, perturbed tether with a slack and a shortening (P < 0)
// segment; one with a zero-length segment; one with a segment centre 3 km outside the shadow's
// cylinder and one 3 km inside it (the Sun direction chosen for that, see edge_sun).
State perturbed(const FullModel& m, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  State x = m.initial_state(0.3, 2e-4);
  const int N = m.node_count();
  const Eigen::AngleAxisd tilt(0.2, Vec3::UnitY());
  for (int i = 1; i < N; ++i) {
    x.segment<3>(FullModel::position_index(i)) = tilt * Vec3(x.segment<3>(FullModel::position_index(i)));
    x.segment<3>(FullModel::position_index(i)) += 0.05 * Vec3(u(rng), u(rng), u(rng));
    x.segment<3>(m.velocity_index(i)) += 0.01 * Vec3(u(rng), u(rng), u(rng));
  }
  // M off its Kepler state, so that no entry of its gravity gradient or drag vanishes by symmetry.
  x.segment<3>(0) += 1e4 * Vec3(u(rng), u(rng), u(rng));
  x.segment<3>(m.velocity_index(0)) += 100.0 * Vec3(u(rng), u(rng), u(rng));
  if (m.environment().heating)
    // T_st ± 30 K: the expansion (≤ 4.5e-4) stays below the tether's static strain (~8e-4).
    for (int j = 1; j <= m.segment_count(); ++j) x[m.temperature_index(j)] = m.environment().thermal.T_st + 30.0 * u(rng);
  return x;
}

void set_segment(const FullModel& m, State& x, int segment, double length_factor, double shortening_rate) {
  // Moves node `segment` and every node below it rigidly along the segment, so that only this
  // segment's length (and its rate) changes.
  const Eigen::Index p = FullModel::position_index(segment);
  const Vec3 above = segment > 1 ? Vec3(x.segment<3>(p - 3)) : Vec3::Zero();
  const Vec3 d = x.segment<3>(p) - above;
  const Vec3 shift = (length_factor - 1.0) * d;
  const Vec3 dv = -shortening_rate * d.normalized();
  for (int i = segment; i < m.node_count(); ++i) {
    x.segment<3>(FullModel::position_index(i)) += shift;
    x.segment<3>(m.velocity_index(i)) += dv;
  }
}

// A Sun direction that puts the centre c of a segment `offset` metres outside (> 0) or inside
// (< 0) the shadow cylinder, on its dark side: e_sun = −cos φ ĉ + sin φ t̂, sin φ = (R_E + offset)/|c|.
Vec3 edge_sun(const Vec3& centre, double re, double offset) {
  const Vec3 c = centre.normalized();
  const Vec3 t = c.cross(Vec3::UnitZ()).normalized();
  const double s = (re + offset) / centre.norm();
  return -std::sqrt(1.0 - s * s) * c + s * t;
}

States states_for(int beads, double e, unsigned switches, unsigned seed) {
  States s;
  const Vec3 probe_sun = Vec3::UnitX();
  const FullModel probe = strong_model(beads, e, switches, probe_sun);
  State x = perturbed(probe, seed);
  set_segment(probe, x, 2, 0.99, 0.0);            // slack: 1% shorter than natural
  set_segment(probe, x, beads, 1.0, 40.0);        // taut, shortening at 40 m/s: P < 0 before the clamp
  s.x.push_back(x);
  s.label.push_back("tilted, slack segment 2, shortening segment " + std::to_string(beads));
  State z = perturbed(probe, seed + 1);
  const Eigen::Index p = FullModel::position_index(beads / 2 + 1);
  const Vec3 gap = z.segment<3>(p) - z.segment<3>(p - 3);
  for (int i = beads / 2 + 1; i < probe.node_count(); ++i) z.segment<3>(FullModel::position_index(i)) -= gap;
  s.x.push_back(z);
  s.label.push_back("zero-length segment " + std::to_string(beads / 2 + 1));
  for (double offset : {3000.0, -3000.0}) {
    s.x.push_back(perturbed(probe, seed + 2));
    s.label.push_back(offset > 0 ? "segment centre 3 km outside the shadow" : "segment centre 3 km inside the shadow");
  }
  return s;
}

}  // namespace

TEST_CASE("full model: exact Jacobian equals Richardson central differences at 64 states, all 16 switch sets",
          "[full][jacobian]") {
  int states_checked = 0;
  for (unsigned switches = 0; switches < 16; ++switches) {
    const int beads = switches % 2 ? 5 : 8;
    const double e = switches % 3 == 0 ? 0.0 : 0.1;
    const States s = states_for(beads, e, switches, 1000u + switches);
    const FullModel probe = strong_model(beads, e, switches, Vec3::UnitX());
    // Pattern entries seen nonzero by the differences in some state of this switch set.
    const FullModel::SparseMatrix pattern = probe.jacobian_pattern();
    const Matrix structure(pattern);
    Matrix seen = Matrix::Zero(pattern.rows(), pattern.cols());
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      const State& x = s.x[k];
      Vec3 sun = -probe.mother_position(x).normalized();  // M and the tether in shadow
      if (k == 0) sun = probe.mother_position(x).normalized();  // all lit
      if (k >= 2) {
        const int j = beads / 2;
        const Vec3 centre = probe.mother_position(x) +
                            0.5 * (probe.relative_position(x, j) + probe.relative_position(x, j + 1));
        sun = edge_sun(centre, probe.parameters().earth_radius, k == 2 ? 3000.0 : -3000.0);
      }
      const FullModel m = strong_model(beads, e, switches, sun);
      INFO("switches j2/drag/srp/heating = " << (switches & 1) << (switches >> 1 & 1) << (switches >> 2 & 1)
                                             << (switches >> 3 & 1) << ", n = " << beads << ", e = " << e << ": "
                                             << s.label[k]);
      const Matrix exact(m.jacobian(x, 0.0));
      // The exact J, formed densely by the product, has no nonzero outside the pattern.
      Matrix product(x.size(), x.size());
      m.jacobian_product(x, 0.0, Matrix::Identity(x.size(), x.size()), product);
      CHECK((product.array() * (structure.array() == 0.0).cast<double>()).abs().maxCoeff() == 0.0);
      CHECK((product - exact).cwiseAbs().maxCoeff() == 0.0);
      const Difference fd = richardson(m, x);
      const Eigen::VectorXd delta = rounding(m, x);
      const auto g = groups(m);
      double worst = 0.0;
      int floor_limited = 0;
      for (const auto& [r0, rn] : g) {
        for (const auto& [c0, cn] : g) {
          const Matrix je = exact.block(r0, c0, rn, cn), jf = fd.jacobian.block(r0, c0, rn, cn);
          const double floor = 3.0 * delta.segment(r0, rn).maxCoeff() / fd.step.segment(c0, cn).minCoeff();
          const double scale = je.cwiseAbs().maxCoeff();
          for (Eigen::Index a = 0; a < rn; ++a)
            for (Eigen::Index b = 0; b < cn; ++b) {
              const bool structural = structure(r0 + a, c0 + b) != 0.0;
              if (!structural) {
                INFO("entry (" << r0 + a << ", " << c0 + b << ") outside the pattern: difference " << jf(a, b));
                CHECK(std::abs(jf(a, b)) <= floor);
              } else if (std::abs(jf(a, b)) > floor) {
                seen(r0 + a, c0 + b) = 1.0;
              }
            }
          if (scale == 0.0) {
            CHECK(jf.cwiseAbs().maxCoeff() <= floor);
            continue;
          }
          const double error = (je - jf).cwiseAbs().maxCoeff();
          if (floor > 1e-7 * scale) ++floor_limited;
          INFO("block at (" << r0 << ", " << c0 << "): |J| = " << scale << ", error " << error << ", floor " << floor);
          CHECK(error <= 1e-7 * scale + floor);
          if (floor <= 1e-7 * scale) worst = std::max(worst, error / scale);
        }
      }
      CHECK(worst <= 1e-7);
      // With M at 5 t every block is resolved to 1e-7, except in the shadow-edge states, whose
      // short steps on r_M leave M's weakest coupling (G_1 − G_0 ≈ 1e-10 s⁻²) to the floor.
      if (switches % 2 && k < 2) CHECK(floor_limited == 0);
      ++states_checked;
    }
    // The pattern is not loose: each of its entries is nonzero at some state of this switch set.
    for (Eigen::Index c = 0; c < pattern.outerSize(); ++c)
      for (FullModel::SparseMatrix::InnerIterator it(pattern, c); it; ++it) {
        INFO("switch set " << switches << ": pattern entry (" << it.row() << ", " << it.col()
                           << ") is zero in every difference Jacobian");
        CHECK(seen(it.row(), it.col()) == 1.0);
      }
  }
  CHECK(states_checked == 64);
}

TEST_CASE("full model: J·V without forming J equals the sparse J times V, in both layouts", "[full][jacobian]") {
  // Every path of the slicing (full_model_jacobian.cpp): k = 3 is a slice of 2 and a single
  // direction, 5 a slice of 4 and a single one, 42 ten slices of 4 and one of 2.
  for (unsigned switches : {0u, 15u}) {
    const FullModel m = strong_model(20, 0.05, switches, Vec3::UnitX());
    const State x = perturbed(m, 7u);
    const Eigen::Index n = m.dimension();
    std::mt19937_64 rng(3);
    std::normal_distribution<double> normal;
    for (const Eigen::Index k : {3, 5, 42}) {
      INFO("switches " << switches << ", k = " << k);
      Matrix v(n, k);
      for (Eigen::Index i = 0; i < v.size(); ++i) v.data()[i] = normal(rng);
      Matrix jv(n, k);
      m.jacobian_product(x, 0.0, v, jv);
      const Matrix sparse_jv = m.jacobian(x, 0.0) * v;
      // Same terms, summed in another order: agreement to a few ulps of the largest term.
      const double scale = (Matrix(m.jacobian(x, 0.0)).cwiseAbs() * v.cwiseAbs()).maxCoeff();
      CHECK((jv - sparse_jv).cwiseAbs().maxCoeff() <= 1e-14 * scale);
      // The transposed layout runs the same arithmetic on the same numbers: the same bits.
      const Matrix vt = v.transpose();
      Matrix jvt(k, n);
      m.transposed_jacobian_product(x, 0.0, vt, jvt);
      CHECK(jvt == jv.transpose());
    }
  }
}

TEST_CASE("full model: (a I − J)⁻¹ b in J's structure solves it to round-off, at all 16 switch sets",
          "[full][jacobian][rosenbrock]") {
  // The states of the test above (with the Sun along x, so that their shadow labels do not
  // apply), for n = 1, 5 and 20 beads. The shifts a = 1/(γh) cover RODAS's steps from 4 ms
  // (a = 1e3, a snap) to 4000 s (a = 1e-3, beyond the section's quarter turn). b has M's
  // components 1e4 times the tether's, as a stage of the orbit has.
  // Oracles: the residual against the dense a I − J (J the exact sparse Jacobian tested above),
  // whatever the conditioning, and Eigen's dense partial-pivoting LU where a I − J is well
  // conditioned (a ≥ 1: κ∞ ≤ 110 measured).
  // Bounds: a stable elimination leaves a normwise backward error of a few n·eps (n = 132, or
  // 153 with heating: 3e-14). y_v = a y_p − b_p cancels as a² outgrows the stiffness, which
  // costs up to a²/‖K‖ ulps: measured 1.6e-13 backward and 3.6e-13 against the dense solve at
  // a = 1e3, against ≤ 9e-14 and ≤ 1e-14 at a ≤ 30 (with heating at most 1.24e-13 backward).
  // Hence 1e-12 for both. M's own six components are compared on their own scale too (the
  // Schur complement's rows 0-2), to 1e-12, and so are the temperatures, which the eliminated
  // y_T = (b_T + Θ y_p)/(a − θ) gives (measured at most 7.8e-16 of theirs).
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  for (unsigned switches = 0; switches < 16; ++switches) {
    const int beads = std::array{20, 5, 1}[switches % 3];
    const FullModel m = strong_model(beads, 0.05, switches, Vec3::UnitX());
    const States s = states_for(beads, 0.05, switches, 5u + switches);
    const Eigen::Index n = m.dimension(), v0 = m.velocity_index(0);
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      FullModel::ShiftedSolver solver;
      REQUIRE(solver.linearise(m, s.x[k], 0.0));
      const Matrix j = Matrix(m.jacobian(s.x[k], 0.0));
      for (const double a : {1e-3, 3e-2, 1.0, 30.0, 1e3}) {
        INFO("switches " << switches << ", " << s.label[k] << ", a = " << a);
        State b(n);
        for (Eigen::Index i = 0; i < n; ++i) b[i] = normal(rng);
        b.segment<3>(0) *= 1e4;
        b.segment<3>(v0) *= 1e4;
        const Matrix w = a * Matrix::Identity(n, n) - j;
        REQUIRE(solver.factorise(a));
        State y = b;
        solver.solve(y);
        const double backward = (w * y - b).lpNorm<Eigen::Infinity>() /
                                (w.lpNorm<Eigen::Infinity>() * y.lpNorm<Eigen::Infinity>() + b.lpNorm<Eigen::Infinity>());
        CHECK(backward < 1e-12);
        if (a < 1.0) continue;
        // The tether's components (all but M's six) on their own scale, M's 1e4 not mixed in,
        // and M's on theirs.
        const State dense = w.partialPivLu().solve(b);
        State difference = y - dense, own = dense, mother_difference = State::Zero(n), mother = State::Zero(n);
        for (const Eigen::Index c : m.mother_components()) {
          mother_difference[c] = difference[c], mother[c] = own[c];
          difference[c] = own[c] = 0.0;
        }
        CHECK(difference.lpNorm<Eigen::Infinity>() < 1e-12 * own.lpNorm<Eigen::Infinity>());
        CHECK(mother_difference.lpNorm<Eigen::Infinity>() < 1e-12 * mother.lpNorm<Eigen::Infinity>());
        const Eigen::Index temperatures = n - 6 * m.node_count();
        if (temperatures > 0)
          CHECK(difference.tail(temperatures).lpNorm<Eigen::Infinity>() < 1e-12 * dense.tail(temperatures).lpNorm<Eigen::Infinity>());
      }
    }
  }
}
