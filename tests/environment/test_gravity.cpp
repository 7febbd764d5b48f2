// Gravity kernels: gradient consistency with the potentials, closed-form values at the
// equator and pole, energy conservation, and the secular J2 node regression of a satellite.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "tether/constants.hpp"
#include "tether/environment/gravity.hpp"
#include "tether/integrator.hpp"
#include "tether/kepler.hpp"

using namespace tether;
using namespace tether::environment;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double mu = constants::mu_earth;
constexpr double re = constants::earth_radius;
constexpr double j2 = constants::j2;
const double delta = 15.0 * constants::pi / 180.0;  // equator inclined δ to the orbit plane (physics.md §2)
const Vec3 spin_axis(0.0, std::sin(delta), std::cos(delta));

// Central-difference gradient of a scalar field f at r with step h in each axis.
template <class F>
Vec3 central_gradient(F&& f, const Vec3& r, double h) {
  Vec3 g;
  for (int i = 0; i < 3; ++i) {
    Vec3 rp = r, rm = r;
    rp[i] += h;
    rm[i] -= h;
    g[i] = (f(rp) - f(rm)) / (2.0 * h);
  }
  return g;
}

const std::vector<Vec3> sample_points = {
    Vec3(6728e3, 0.0, 0.0),         Vec3(0.0, 6728e3, 0.0),          Vec3(0.0, 0.0, 6728e3),
    Vec3(3.1e6, -4.2e6, 4.4e6),     Vec3(-5.0e6, 2.5e6, -3.9e6),     Vec3(1.0e6, 6.9e6, -0.5e6),
    6728e3 * spin_axis,             Vec3(4.0e6, 4.0e6, 4.0e6) * 1.2,
};

// Point mass + J2 satellite: x = (r, v).
struct J2Satellite {
  Vec3 k;
  Eigen::Index dimension() const { return 6; }
  void operator()(const State& x, State& dxdt, double /*t*/) const {
    const Vec3 r = x.head<3>();
    dxdt.head<3>() = x.segment<3>(3);
    dxdt.segment<3>(3) = point_mass_acceleration(r, mu) + j2_acceleration(r, mu, re, j2, k);
  }
};
static_assert(System<J2Satellite>);

}  // namespace

TEST_CASE("J2 acceleration is minus the gradient of the J2 potential", "[gravity]") {
  // Step h = 20 m (h/r ≈ 3e-6). Truncation of the central difference is (h²/6)|V'''|, and for
  // V ∝ r⁻³·P2 each derivative brings a factor ≲ 10/r, so relative truncation ≲ 2(h/r)² ≈ 2e-11.
  // Round-off is ε|V|/h against |∇V| ≈ 3|V|/r, i.e. ≈ ε r/(3h) ≈ 3e-11. Both are well below 1e-9.
  const double h = 20.0;
  auto potential = [](const Vec3& r) { return j2_potential(r, mu, re, j2, spin_axis); };
  for (const Vec3& r : sample_points) {
    const Vec3 a = j2_acceleration(r, mu, re, j2, spin_axis);
    const Vec3 a_fd = -central_gradient(potential, r, h);
    const double error = (a - a_fd).norm() / a.norm();
    INFO("r = " << r.transpose() << ", |a_J2| = " << a.norm() << ", relative FD mismatch " << error);
    CHECK(error < 1e-9);
  }
}

TEST_CASE("point-mass acceleration is minus the gradient of -mu/r", "[gravity]") {
  // Same step argument as above: |V| ≈ 6e7 m²/s², so round-off ≈ ε|V|/h ≈ 7e-10 m/s² against
  // |g| ≈ 9 m/s² (≈ 1e-10 relative), truncation ≈ (h/r)² ≈ 1e-11.
  const double h = 20.0;
  auto potential = [](const Vec3& r) { return point_mass_potential(r, mu); };
  for (const Vec3& r : sample_points) {
    const Vec3 a = point_mass_acceleration(r, mu);
    const double error = (a + central_gradient(potential, r, h)).norm() / a.norm();
    INFO("relative FD mismatch " << error);
    CHECK(error < 1e-9);
    CHECK_THAT(a.norm(), WithinRel(mu / r.squaredNorm(), 1e-15));
  }
}

TEST_CASE("J2 acceleration at the equator and the pole matches the closed form", "[gravity]") {
  // Oracle: on the equator (r·k = 0) the J2 term is -(3/2) J2 μ R_E²/r⁴ r̂ (extra inward pull);
  // over the pole (r ∥ k) it is +3 J2 μ R_E²/r⁴ r̂ (weaker gravity). Only rounding separates them.
  const double r = re + 350e3;
  const double scale = j2 * mu * re * re / std::pow(r, 4);
  const Vec3 equator = r * Vec3(1.0, 0.0, 0.0);  // X is normal to k = (0, sin δ, cos δ)
  const Vec3 a_eq = j2_acceleration(equator, mu, re, j2, spin_axis);
  CHECK_THAT(a_eq.x(), WithinRel(-1.5 * scale, 1e-14));
  CHECK_THAT(a_eq.tail<2>().norm(), WithinAbs(0.0, 1e-15 * scale));

  const Vec3 a_pole = j2_acceleration(r * spin_axis, mu, re, j2, spin_axis);
  CHECK_THAT((a_pole - 3.0 * scale * spin_axis).norm(), WithinAbs(0.0, 1e-14 * scale));
  CHECK_THAT(j2_potential(r * spin_axis, mu, re, j2, spin_axis), WithinRel(mu / r * j2 * (re / r) * (re / r), 1e-14));
}

TEST_CASE("J2 node regression of a single satellite matches -1.5 n J2 (R_E/p)^2 cos i", "[gravity]") {
  // Circular 350 km orbit in the XY plane (physics.md §2); the equator is inclined δ = 15° to it.
  const double rp = re + 350e3;
  const double n = std::sqrt(mu / (rp * rp * rp));
  const double period = 2.0 * constants::pi / n;
  State x0(6);
  x0 << 0.0, rp, 0.0, -std::sqrt(mu / rp), 0.0, 0.0;

  // The node is k × h (the orbit plane cut by the equator), measured in the equatorial plane
  // from X (the initial ascending node) toward e2 = k × X.
  const Vec3 e1 = Vec3::UnitX();
  const Vec3 e2 = spin_axis.cross(e1);
  auto energy = [&](const State& x) {
    const Vec3 r = x.head<3>();
    return 0.5 * x.segment<3>(3).squaredNorm() + point_mass_potential(r, mu) + j2_potential(r, mu, re, j2, spin_axis);
  };
  const double energy0 = energy(x0);

  IntegratorSettings settings;
  settings.rtol = 1e-11;
  settings.atol = 1e-8;  // below rtol·|v| ≈ 8e-8 m/s, so the relative control governs
  std::vector<double> times, nodes;
  double max_energy_error = 0.0;
  double unwrap = 0.0, previous = 0.0;
  integrate_observed(J2Satellite{spin_axis}, x0, 0.0, 10.0 * period, period / 200.0, settings,
                     [&](double t, const State& x) {
                       const Vec3 h = x.head<3>().cross(x.segment<3>(3));
                       const Vec3 node = spin_axis.cross(h);
                       double angle = std::atan2(node.dot(e2), node.dot(e1));
                       if (!nodes.empty() && angle - previous > constants::pi) unwrap -= 2.0 * constants::pi;
                       if (!nodes.empty() && angle - previous < -constants::pi) unwrap += 2.0 * constants::pi;
                       previous = angle;
                       times.push_back(t);
                       nodes.push_back(angle + unwrap);
                       max_energy_error = std::max(max_energy_error, std::abs(energy(x) - energy0));
                       return true;
                     });

  // Least-squares slope over 10 orbits: the osculating node oscillates at 2n, and a fit over an
  // integer number of those periods averages it out.
  const double count = static_cast<double>(times.size());
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t i = 0; i < times.size(); ++i) {
    st += times[i];
    sy += nodes[i];
    stt += times[i] * times[i];
    sty += times[i] * nodes[i];
  }
  const double rate = (count * sty - st * sy) / (count * stt - st * st);
  const double cos_i = spin_axis.dot(Vec3::UnitZ());
  const double expected = -1.5 * n * j2 * (re / rp) * (re / rp) * cos_i;
  INFO("measured node rate " << rate << " rad/s, first-order theory " << expected << " rad/s, relative difference "
                             << rate / expected - 1.0);
  // 1%: the theory is first order in J2; the neglected terms (J2² secular terms, the O(J2) offset
  // between the Keplerian initial elements and the mean elements) are ~0.1%.
  CHECK_THAT(rate, WithinRel(expected, 0.01));

  // The potentials make E = v²/2 + V_pm + V_J2 an invariant. Dopri5 at rtol 1e-11 over ~10⁴ steps
  // drifts at most ~1e-11 per step relative; allow 1e-8 of |E|.
  INFO("max |E - E0| = " << max_energy_error << " J/kg, |E0| = " << std::abs(energy0));
  CHECK(max_energy_error < 1e-8 * std::abs(energy0));
}

TEST_CASE("point-mass potential difference equals the difference of potentials, without cancellation",
          "[gravity]") {
  // Oracle: −μ/|r+ρ| + μ/|r| in long double (64-bit mantissa): its cancellation of up to seven
  // digits still leaves ~2e-13 relative accuracy for ρ of metres; the kernel must be within 1e-12.
  const Vec3 r(1.2e6, 6.6e6, -3.0e5);
  for (const Vec3& rho : {Vec3(0.0, -1e4, 0.0), Vec3(3.0, -2.0, 1.0), Vec3(-5e3, 2e3, 7e2)}) {
    const long double a = std::sqrt((long double)r.squaredNorm()), b = std::sqrt((long double)(r + rho).squaredNorm());
    const long double exact = -(long double)mu / b + (long double)mu / a;
    const double kernel = environment::point_mass_potential_difference(r, rho, mu);
    INFO("rho = " << rho.transpose());
    CHECK(std::abs(kernel - (double)exact) <= 1e-12 * std::abs((double)exact));
  }
}
