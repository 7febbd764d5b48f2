#pragma once
// The /bifurcation group of a result file: written by a sweep (whole or one shard) and by
// `tether merge`, read back by merge. One writer serves all three, so a merged file has
// the same datasets, bit for bit, as the unsharded run.
//
//   /bifurcation/<section_key>   grid coordinate (e.g. orbit_eccentricity), swept key's unit
//   /bifurcation/sample          0..N-1, index of the recorded perigee passage (coordinate)
//   /bifurcation/pitch           θ at the passages [rad], grid × sample, NaN-padded
//   /bifurcation/pitch_rate      θ̇ [rad/s], likewise
//   /bifurcation/time            passage times [s] from the point's start, likewise
//   /bifurcation/status          0 ok, 1 integration_failed, 2 not_converged, 3 invalid_argument
//                                (flag_values / flag_meanings)
//   /bifurcation/message         why a point failed (or the Lyapunov estimate's trouble)
//   /bifurcation/recorded        passages recorded per point
//   /bifurcation/point_index     index of each point in the whole grid
//   /bifurcation/orbital_period  Kepler period of the point's orbit [s]
//   /bifurcation/lyapunov        largest Lyapunov exponent [1/s] (analysis.lyapunov = true)
//   /bifurcation/lyapunov_per_orbit  the same times the orbital period [1/orbit]
//   /bifurcation/{rhs_calls, accepted_steps, rejected_steps, jacobian_evaluations,
//                 factorisations}  each point's work counters (work_counters.hpp) [1], int64,
//                 over its orbit diagram and its λ1 integration
// Group attributes: parameter, case_hash, points (whole grid), samples, shard ("K/N";
// "1/1" for a whole sweep), seeding, continuation_block, transient_orbits, lyapunov, section,
// and the work counters summed over the file's points (ResultFile::write_work_counters).
#include <cstdint>
#include <string>
#include <vector>

#include "checkpoint.hpp"
#include "tether/analysis/result_file.hpp"

namespace tether::sweep {

struct SweepMeta {
  std::string parameter;  // swept key
  std::string units;      // its unit
  std::string long_name;  // its meaning
  std::uint64_t case_hash = 0;
  std::int64_t points = 0;  // in the whole grid
  std::int64_t samples = 0;
  std::string shard = "1/1";
  std::string seeding;
  std::int64_t continuation_block = 0;
  std::int64_t transient_orbits = 0;
  bool lyapunov = false;
};

// records: sorted by index.
void write_bifurcation(ResultFile& out, const SweepMeta& meta, const std::vector<PointRecord>& records);

struct BifurcationFile {
  SweepMeta meta;
  std::string model;  // root attribute
  std::vector<PointRecord> records;
};
BifurcationFile read_bifurcation(const std::string& path);  // throws OutputError
// Copies every attribute of /parameters in `from` into a new /parameters in `out`.
void copy_parameters(const std::string& from, ResultFile& out);

}  // namespace tether::sweep
