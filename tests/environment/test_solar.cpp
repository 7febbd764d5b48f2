// Shadow and solar-pressure kernels: eclipse fraction against asin(R_E/r)/π, the switching
// function, and the plate / element forces against their closed forms.
#include <catch2/catch.hpp>

#include <cmath>
#include <iomanip>
#include <random>

#include "tether/constants.hpp"
#include "tether/environment/solar.hpp"
#include "tether/kepler.hpp"

using namespace tether;
using namespace tether::environment;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double re = constants::earth_radius;
constexpr double pi = constants::pi;
const Vec3 e_sun = Vec3::UnitX();  // γ = 0 (physics.md §5)

// The composition the model applies to each lit node (the kernels themselves are unmasked).
Vec3 masked_plate_force(const Vec3& r, double alpha_r, double area) {
  return in_shadow(r, e_sun, re) ? Vec3::Zero()
                                 : solar_pressure_plate(constants::solar_pressure, alpha_r, area, e_sun);
}

}  // namespace

TEST_CASE("in_shadow and shadow_function on simple points", "[solar]") {
  const double r = re + 350e3;
  CHECK(in_shadow(Vec3(-r, 0, 0), e_sun, re));          // anti-sun point
  CHECK_FALSE(in_shadow(Vec3(r, 0, 0), e_sun, re));     // sub-solar point
  CHECK_FALSE(in_shadow(Vec3(0, r, 0), e_sun, re));     // terminator
  CHECK(in_shadow(Vec3(-1e9, 0.99 * re, 0), e_sun, re));   // far down the cylinder, inside
  CHECK_FALSE(in_shadow(Vec3(-1e9, 0, 1.01 * re), e_sun, re));  // just outside it
  CHECK_THAT(shadow_function(Vec3(-1e9, 0, re), e_sun, re), WithinAbs(0.0, 1e-6));

  // For points above the surface the switching function is negative exactly in shadow, and it is
  // continuous across the terminator plane r·e_sun = 0.
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int disagreements = 0;
  for (int i = 0; i < 20000; ++i) {
    Vec3 p(u(rng), u(rng), u(rng));
    p = p.normalized() * (re + 100e3 + 2e6 * (u(rng) + 1.0));
    if (in_shadow(p, e_sun, re) != (shadow_function(p, e_sun, re) < 0.0)) ++disagreements;
  }
  CHECK(disagreements == 0);
  const Vec3 q(0.0, 3e6, 6e6);
  const Vec3 dx = 1e-3 * e_sun;
  CHECK_THAT(shadow_function(q + dx, e_sun, re) - shadow_function(q - dx, e_sun, re), WithinAbs(0.0, 1e-6));
}

TEST_CASE("eclipse fraction at 350 km with the Sun in the orbit plane is asin(R_E/r)/pi", "[solar]") {
  // Oracle: on a circular orbit of radius r in the XY plane with e_sun = X, the point is dark for
  // |u - π| < asin(R_E/r), so the dark fraction is asin(R_E/r)/π (≈ 0.397 at 350 km).
  const double r = re + 350e3;
  const KeplerOrbit orbit = KeplerOrbit::from_perigee(constants::mu_earth, r, 0.0, pi / 2);
  const double expected = std::asin(re / r) / pi;

  // (1) Fine sampling: on a circular orbit ν is uniform in time. N = 10⁵ midpoints resolve the
  // fraction to 2/N = 2e-5, far inside 0.5%.
  const int samples = 100000;
  int dark = 0;
  for (int i = 0; i < samples; ++i) {
    if (in_shadow(orbit.state(2.0 * pi * (i + 0.5) / samples).position, e_sun, re)) ++dark;
  }
  const double sampled = static_cast<double>(dark) / samples;

  // (2) Entry and exit located by bisection on the switching function along the orbit.
  auto g = [&](double nu) { return shadow_function(orbit.state(nu).position, e_sun, re); };
  auto bisect = [&](double lo, double hi) {  // g(lo) and g(hi) have opposite signs
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      ((g(mid) < 0.0) == (g(lo) < 0.0) ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  // The orbit has u = ω + ν = π/2 + ν; the anti-sun point u = π is ν = π/2.
  const double entry = bisect(0.0, pi / 2), exit = bisect(pi / 2, pi);
  const double located = (exit - entry) / (2.0 * pi);

  INFO(std::setprecision(9) << "sampled " << sampled << ", located " << located << ", closed form " << expected);
  CHECK_THAT(sampled, WithinRel(expected, 0.005));
  CHECK_THAT(located, WithinRel(expected, 0.005));
  CHECK_THAT(expected, WithinAbs(0.397, 0.0005));  // the value quoted in the issue, to its digits
}

TEST_CASE("solar pressure on a Sun-facing plate, masked by the shadow", "[solar]") {
  const double alpha_r = 0.5, area = 100.0;
  const double r = re + 350e3;
  const Vec3 lit = masked_plate_force(Vec3(0.0, r, 0.0), alpha_r, area);
  CHECK_THAT(lit.norm(), WithinRel(constants::solar_pressure * (1.0 + alpha_r) * area, 1e-15));
  CHECK_THAT(lit.normalized().dot(e_sun), WithinRel(-1.0, 1e-15));  // pushes away from the Sun
  CHECK(masked_plate_force(Vec3(-r, 0.0, 0.0), alpha_r, area) == Vec3::Zero());
}

TEST_CASE("solar pressure on a tether element scales with |sin beta|", "[solar]") {
  const double p = constants::solar_pressure, alpha_r = 0.3, d = 1.128e-3, length = 500.0;
  // Parallel to the sunlight: the element casts no cross-section.
  CHECK(solar_pressure_element(p, alpha_r, d, length * e_sun, e_sun).norm() == 0.0);
  CHECK(solar_pressure_element(p, alpha_r, d, -length * e_sun, e_sun).norm() == 0.0);
  // Perpendicular: full cross-section d ℓ.
  const Vec3 f_perp = solar_pressure_element(p, alpha_r, d, Vec3(0.0, 0.0, length), e_sun);
  CHECK_THAT(f_perp.norm(), WithinRel(p * (1.0 + alpha_r) * d * length, 1e-15));
  CHECK_THAT(f_perp.normalized().dot(e_sun), WithinRel(-1.0, 1e-15));
  // At β = 30°, |sin β| = ½.
  const Vec3 seg30 = length * Vec3(std::cos(pi / 6), std::sin(pi / 6), 0.0);
  CHECK_THAT(abs_sin_beta(seg30, e_sun), WithinRel(0.5, 1e-14));
  CHECK_THAT(abs_sin_beta(-seg30, e_sun), WithinRel(0.5, 1e-14));
  CHECK_THAT(solar_pressure_element(p, alpha_r, d, seg30, e_sun).norm(), WithinRel(0.5 * f_perp.norm(), 1e-14));
  // A degenerate segment gives zero, not NaN.
  CHECK(abs_sin_beta(Vec3::Zero(), e_sun) == 0.0);
  CHECK(solar_pressure_element(p, alpha_r, d, Vec3::Zero(), e_sun) == Vec3::Zero());
}
