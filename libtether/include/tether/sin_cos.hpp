#pragma once
// sin x and cos x together, inline: the reduced model's true anomaly ν needs both in every RHS
// call, where glibc's sincos (an out-of-line call that saves and restores the SSE rounding
// mode) took 22% of the Fig. 14 sweep's time (perf) and a third of its instructions
// (callgrind; results/BENCHMARKS.md). This version takes about a third of the instructions.
//
//   k = round(x · 2/π),  r = x − k π/2 ∈ [−π/4, π/4]     (Cody & Waite: π/2 = hi + lo, two FMAs)
//   sin r = r + r³ S(r²),   cos r = 1 − r²/2 + r⁴ C(r²)   (degree-13 and -12 minimax polynomials)
//   (sin x, cos x) = (sin r, cos r), (cos r, −sin r), (−sin r, −cos r), (−cos r, sin r) for k mod 4 = 0..3
//
// symbol  unit  meaning
//   x     rad   argument, |x| < 2^30 (beyond that, and for NaN or ±∞, std::sin and std::cos)
//   k     -     the nearest multiple of π/2, an exact integer in a double
//   r     rad   reduced argument, within 1.2e-16 absolute of x − kπ/2 (one rounding per FMA)
//
// Accuracy: within 2.2e-16 (one ulp of 1) absolute of sin x and cos x over |x| < 2^30: 1.7e-16
// measured against long-double references on 2·10^6 arguments, where glibc's, correctly rounded,
// are within 5.6e-17 (tests/core/test_kepler.cpp checks it against glibc). Near a zero
// of sin or cos the error is absolute, not relative; the reduced model uses the values only in
// w = 1 + e cos ν and ν̈ ∝ sin ν, where absolute error is what counts.
// Sources: W. J. Cody and W. Waite, Software Manual for the Elementary Functions (1980), ch. 8;
// the polynomial coefficients are those of fdlibm's k_sin.c and k_cos.c (Sun Microsystems, 1993),
// whose approximation errors on [−π/4, π/4] are below 2^−58.
#include <cmath>
#include <cstdint>

namespace tether {

struct SinCos {
  double sin;
  double cos;
};

inline SinCos sin_cos(double x) noexcept {
  if (!(std::abs(x) < 1073741824.0)) return {std::sin(x), std::cos(x)};  // 2^30, NaN, ±∞
  constexpr double two_over_pi = 6.36619772367581382433e-01;
  constexpr double pio2_hi = 1.57079632679489655800e+00;  // π/2 rounded to a double
  constexpr double pio2_lo = 6.12323399573676603587e-17;  // π/2 − pio2_hi
  const double k = std::nearbyint(x * two_over_pi);
  double r = std::fma(-k, pio2_hi, x);  // exact product, one rounding
  r = std::fma(-k, pio2_lo, r);
  const double z = r * r;
  const double s = r + r * z *
                           (-1.66666666666666324348e-01 +
                            z * (8.33333333332248946124e-03 +
                                 z * (-1.98412698298579493134e-04 +
                                      z * (2.75573137070700676789e-06 +
                                           z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  const double c = 1.0 - 0.5 * z +
                   z * z *
                       (4.16666666666666019037e-02 +
                        z * (-1.38888888888741095749e-03 +
                             z * (2.48015872894767294178e-05 +
                                  z * (-2.75573143513906633035e-07 +
                                       z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
  const auto quadrant = static_cast<std::int64_t>(k) & 3;  // two's complement: also right for k < 0
  const double a = (quadrant & 1) ? c : s, b = (quadrant & 1) ? s : c;
  return {(quadrant & 2) ? -a : a, ((quadrant + 1) & 2) ? -b : b};
}

}  // namespace tether
