#pragma once
// The batch sweep driver behind `tether bifurcation`: an orbit diagram over a grid of one
// case key, on OpenMP threads, MPI ranks and/or one shard, checkpointed and resumable.
//
// Per grid point i (case = base case with the swept key set to value i):
//   seed    fixed: model.initial_state(initial.pitch, initial.pitch_rate) at t = 0;
//           continuation (not the first point of a chain, predecessor ok): the
//           predecessor's state at its last recorded perigee passage, carried over in the
//           orbital frame to the perigee of this point's orbit at t = 0 (carry_over()). The
//           reduced model keeps (x, ẋ, y, ẏ) and sets ν = 0 (appended when e > 0, dropped at
//           e = 0); the full model keeps every node's position and velocity relative to M in
//           M's rotating orbital frame and puts M on the new orbit's perigee state.
//   run     analysis::orbit_diagram_point with the model's own section (perigee passage):
//           analysis.transient_orbits passages discarded, analysis.samples recorded, and
//           a time limit of 1.5 (N_tr + N + 2) orbital periods.
//   λ1      with analysis.lyapunov = true, the two-trajectory largest exponent from the
//           final state, over analysis.lyapunov_time (0: 200 orbits), renormalised every
//           analysis.renormalisation_interval (0: 1/20 orbit).
// Failures (IntegrationError, re-entry, too few passages) are recorded in the point's
// status and message; the sweep goes on.
//
// Parallelism (grid.hpp): units are dealt round-robin to shards (--shard K/N), then to MPI
// ranks; each process runs its units on OpenMP threads with dynamic scheduling, one model
// copy per point. A continuation chain is one unit, so it runs in order on one thread.
// Every point's arithmetic depends on the case and its seed only, so the datasets are
// bitwise identical for any thread, rank or shard count.
//
// Checkpoint (checkpoint.hpp): every finished point is appended to
// "<output>.checkpoint[.<rank>]". --resume reads all of them, refuses one from another
// case or grid, and computes only the missing points. SIGINT/SIGTERM stop the points in
// flight (they are not recorded), sync the checkpoint and exit with 128 + signal; a
// second signal kills at once (interrupt.hpp; the handlers before the sweep are put back
// after it). The checkpoint files are deleted once the output is committed.
#include <cstddef>
#include <functional>
#include <optional>
#include <string>

#include "grid.hpp"
#include "tether/case.hpp"

namespace tether::sweep {

// Called after each recorded point with (points done, points in all) of this process,
// including those done before a resume; from a worker thread, one call at a time. It may
// call request_stop() (interrupt.hpp) to end the sweep as a signal would.
using PointCallback = std::function<void(std::size_t done, std::size_t total)>;

struct SweepRequest {
  Case config;
  std::string output;
  bool force = false;
  bool resume = false;
  bool quiet = false;
  std::optional<Shard> shard;
  int threads = 0;  // 0: OpenMP's default (OMP_NUM_THREADS or all cores)
  std::string command_line;
  PointCallback on_point;  // e.g. the Python module's progress callback; empty: none
};

// Runs the sweep; returns the process exit status (0 done, 128 + signal when interrupted).
// Bad input throws CaseError / cli::UsageError / OutputError / CheckpointError.
int run_sweep(const SweepRequest& request);

}  // namespace tether::sweep
