#pragma once
// Four doubles in the lanes of one AVX2 register, for integrating four small systems at once.
//
// Why: the reduced model's RHS costs 6-9 ns, but each Dormand-Prince stage waits on the one
// before, so a step is a dependent chain of square roots and divisions (about 225 ns of
// latency per step, results/BENCHMARKS.md). Four independent integrations in the four lanes
// run in about the latency of one. Each lane's arithmetic is elementwise, so a lane's result
// does not depend on what the other three hold.
//
// Lanes is GCC's vector extension (also understood by Clang): +, −, ×, / and comparisons
// act lane by lane; a comparison gives a LaneMask, −1 where true and 0 where false. The
// functions below have double overloads, so that one template serves the scalar path and
// the lanes (reduced_model.hpp, sin_cos.hpp).
//
// These headers are included by code built without AVX too (a user's, the x86-64 baseline),
// where a 32-byte vector passed or returned by value has another ABI than in tether's
// x86-64-v3 objects (GCC warns: -Wpsabi). So a function that does so is always inlined, and
// any other takes Lanes by const reference, and no call between two objects can cross that
// ABI; the warning is silenced around the definitions (TETHER_LANES_BEGIN/END). Built
// without AVX the lanes still compute the same bits, in two SSE2 halves; the sweep uses them
// on x86-64 (orbit_diagram_task.cpp), measured faster in both builds.
#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__GNUC__) && !defined(__clang__)
#define TETHER_LANES_BEGIN _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic ignored \"-Wpsabi\"")
#define TETHER_LANES_END _Pragma("GCC diagnostic pop")
#else
#define TETHER_LANES_BEGIN
#define TETHER_LANES_END
#endif

TETHER_LANES_BEGIN
namespace tether {

inline constexpr int lane_count = 4;
typedef double Lanes __attribute__((vector_size(32)));
typedef std::int64_t LaneMask __attribute__((vector_size(32)));

[[gnu::always_inline]] inline Lanes lane_broadcast(double v) { return Lanes{v, v, v, v}; }

[[gnu::always_inline]] inline Lanes lane_sqrt(Lanes v) {
  Lanes r;
  for (int i = 0; i < lane_count; ++i) r[i] = std::sqrt(v[i]);  // one vsqrtpd with x86-64-v3 and -fno-math-errno
  return r;
}
[[gnu::always_inline]] inline double lane_sqrt(double v) { return std::sqrt(v); }

[[gnu::always_inline]] inline Lanes lane_abs(Lanes v) {
  Lanes r;
  for (int i = 0; i < lane_count; ++i) r[i] = std::abs(v[i]);
  return r;
}

[[gnu::always_inline]] inline Lanes lane_nearbyint(Lanes v) {
  Lanes r;
  for (int i = 0; i < lane_count; ++i) r[i] = std::nearbyint(v[i]);  // one vroundpd with x86-64-v3
  return r;
}
[[gnu::always_inline]] inline double lane_nearbyint(double v) { return std::nearbyint(v); }

// a where mask is set, else b, lane by lane (bitwise: Clang has no ?: on these vectors).
[[gnu::always_inline]] inline Lanes lane_select(LaneMask mask, Lanes a, Lanes b) {
  LaneMask ia, ib;
  std::memcpy(&ia, &a, sizeof a);
  std::memcpy(&ib, &b, sizeof b);
  const LaneMask r = (mask & ia) | (~mask & ib);
  Lanes out;
  std::memcpy(&out, &r, sizeof out);
  return out;
}
[[gnu::always_inline]] inline double lane_select(bool mask, double a, double b) { return mask ? a : b; }

[[gnu::always_inline]] inline bool lane_any(LaneMask m) {
  for (int i = 0; i < lane_count; ++i)
    if (m[i]) return true;
  return false;
}

}  // namespace tether
TETHER_LANES_END
