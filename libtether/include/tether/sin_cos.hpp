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

#include "tether/lanes.hpp"

TETHER_LANES_BEGIN
namespace tether {

template <class T>
struct BasicSinCos {
  T sin;
  T cos;
};
using SinCos = BasicSinCos<double>;

namespace detail {

inline double fused(double a, double b, double c) { return std::fma(a, b, c); }
[[gnu::always_inline]] inline Lanes fused(Lanes a, Lanes b, Lanes c) {
  Lanes r;
  for (int i = 0; i < lane_count; ++i) r[i] = std::fma(a[i], b[i], c[i]);  // one vfmadd with x86-64-v3
  return r;
}

// (sin r, cos r) placed in the quadrant k mod 4, as in the table above.
inline SinCos place(double k, double s, double c) {
  const auto quadrant = static_cast<std::int64_t>(k) & 3;  // two's complement: also right for k < 0
  const double a = (quadrant & 1) ? c : s, b = (quadrant & 1) ? s : c;
  return {(quadrant & 2) ? -a : a, ((quadrant + 1) & 2) ? -b : b};
}
// The same with k mod 4 = k − 4 floor(k/4) in doubles (exact for |k| < 2^52): AVX2 has no
// conversion of four doubles to 64-bit integers.
[[gnu::always_inline]] inline BasicSinCos<Lanes> place(Lanes k, Lanes s, Lanes c) {
  Lanes q;
  for (int i = 0; i < lane_count; ++i) q[i] = k[i] - 4.0 * std::floor(0.25 * k[i]);
  const LaneMask odd = (q == 1.0) | (q == 3.0), second_half = q >= 2.0, cos_negative = (q == 1.0) | (q == 2.0);
  const Lanes a = lane_select(odd, c, s), b = lane_select(odd, s, c);
  return {lane_select(second_half, -a, a), lane_select(cos_negative, -b, b)};
}

// |x| < 2^30.
template <class T>
[[gnu::always_inline]] inline BasicSinCos<T> sin_cos_reduced(const T& x) {
  constexpr double two_over_pi = 6.36619772367581382433e-01;
  constexpr double pio2_hi = 1.57079632679489655800e+00;  // π/2 rounded to a double
  constexpr double pio2_lo = 6.12323399573676603587e-17;  // π/2 − pio2_hi
  const T k = lane_nearbyint(x * two_over_pi);
  T r = fused(-k, T{} + pio2_hi, x);  // exact product, one rounding
  r = fused(-k, T{} + pio2_lo, r);
  const T z = r * r;
  const T s = r + r * z *
                      (-1.66666666666666324348e-01 +
                       z * (8.33333333332248946124e-03 +
                            z * (-1.98412698298579493134e-04 +
                                 z * (2.75573137070700676789e-06 +
                                      z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  const T c = 1.0 - 0.5 * z +
              z * z *
                  (4.16666666666666019037e-02 +
                   z * (-1.38888888888741095749e-03 +
                        z * (2.48015872894767294178e-05 +
                             z * (-2.75573143513906633035e-07 +
                                  z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
  return place(k, s, c);
}

}  // namespace detail

inline SinCos sin_cos(double x) noexcept {
  if (!(std::abs(x) < 1073741824.0)) return {std::sin(x), std::cos(x)};  // 2^30, NaN, ±∞
  return detail::sin_cos_reduced(x);
}

// Four arguments at once, each lane as sin_cos(double) gives it.
[[gnu::always_inline]] inline BasicSinCos<Lanes> sin_cos(Lanes x) noexcept {
  if (lane_any(!(lane_abs(x) < 1073741824.0))) {
    BasicSinCos<Lanes> out;
    for (int i = 0; i < lane_count; ++i) {
      const SinCos one = sin_cos(x[i]);
      out.sin[i] = one.sin;
      out.cos[i] = one.cos;
    }
    return out;
  }
  return detail::sin_cos_reduced(x);
}

}  // namespace tether
TETHER_LANES_END
