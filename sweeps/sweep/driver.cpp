#include "driver.hpp"

#include <omp.h>
#include <signal.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <utility>
#include <mutex>
#include <stdexcept>
#include <vector>

#ifdef TETHER_WITH_MPI
#include <mpi.h>
#endif

#include "../cli/options.hpp"
#include "checkpoint.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/analysis/status.hpp"

namespace tether::sweep {

namespace {

// ---- interruption -----------------------------------------------------------------------
// SIGINT/SIGTERM while the points run: interrupt.hpp's StopOnSignal, polled by stopping().

// A checkpoint write that failed (a full disk): it stops every worker as a signal does, but
// the run then ends as a failed run, not as an interrupted one.
std::atomic<bool> write_failed{false};
std::mutex write_failure_lock;
std::string write_failure;

}  // namespace

bool stopping() { return stop_requested() || write_failed.load(std::memory_order_relaxed); }

namespace {

// ---- MPI ------------------------------------------------------------------------------------

#ifndef TETHER_WITH_MPI
// How many processes a launcher started, from the size its environment announces (Open MPI,
// MPICH/Hydra and srun --mpi=pmi2, MVAPICH), and from which variable; 1 and "" without one.
std::pair<long long, std::string> launched_processes() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "MV2_COMM_WORLD_SIZE"}) {
    long long n = 0;
    const char* text = std::getenv(v);
    if (text && parse_integer(text, n) && n > 1) return {n, std::string(v) + " = " + text};
  }
  return {1, ""};
}
#else
// Started only under a launcher (mpirun, srun), so that a plain run never needs MPI.
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}
#endif

class Mpi {
 public:
  Mpi() {
#ifndef TETHER_WITH_MPI
    // Each copy would compute the whole sweep, and all of them would race on one output file.
    const auto [processes, source] = launched_processes();
    if (processes > 1)
      throw cli::UsageError("launched as " + std::to_string(processes) + " processes (" + source +
                            "), but this tether was built without MPI: build it with MPI (cmake --preset release, "
                            "or -DTETHER_WITH_MPI=ON with libopenmpi-dev installed), or run it once without mpirun "
                            "(--threads T on one machine, --shard K/N for job arrays)");
#endif
#ifdef TETHER_WITH_MPI
    if (!launched_by_mpi()) return;
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    active_ = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
#endif
  }
  ~Mpi() {
#ifdef TETHER_WITH_MPI
    if (active_) MPI_Finalize();
#endif
  }
  Mpi(const Mpi&) = delete;
  Mpi& operator=(const Mpi&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  void barrier() const {
#ifdef TETHER_WITH_MPI
    if (active_) MPI_Barrier(MPI_COMM_WORLD);
#endif
  }
  int max(int v) const {
#ifdef TETHER_WITH_MPI
    if (active_) MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
#endif
    return v;
  }
  long sum(long v) const {
#ifdef TETHER_WITH_MPI
    if (active_) MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
#endif
    return v;
  }
  // Concatenates every rank's bytes on rank 0 (in rank order); other ranks get "".
  std::string gather(const std::string& mine) const {
#ifdef TETHER_WITH_MPI
    if (active_ && size_ > 1) {
      int n = static_cast<int>(mine.size());
      std::vector<int> sizes(static_cast<std::size_t>(size_)), offsets(static_cast<std::size_t>(size_));
      MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
      std::string all;
      if (rank_ == 0) {
        long total = 0;
        for (int r = 0; r < size_; ++r) {
          offsets[static_cast<std::size_t>(r)] = static_cast<int>(total);
          total += sizes[static_cast<std::size_t>(r)];
        }
        all.resize(static_cast<std::size_t>(total));
      }
      MPI_Gatherv(mine.data(), n, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
      return all;
    }
#endif
    return mine;
  }
  [[noreturn]] void abort(int code) const {
#ifdef TETHER_WITH_MPI
    if (active_) MPI_Abort(MPI_COMM_WORLD, code);
#endif
    std::exit(code);
  }

 private:
  bool active_ = false;
  int rank_ = 0, size_ = 1;
};

// ---- the sweep ------------------------------------------------------------------------------

struct Work {
  const PointTask& task;
  const std::map<std::int64_t, PointOutcome>& done;  // from checkpoints; read-only while running
  CheckpointWriter& writer;
  Progress& progress;
  std::vector<PointOutcome>& fresh;  // computed in this run
  std::mutex& lock;
  long abort_after;  // test hook: SIGKILL ourselves after this many records (0: never)
  const PointCallback& on_point;
  std::size_t total, already;  // as in Progress: the points this process shows
  long appended = 0;
};

std::string point_text(const PointTask& task, const PointOutcome& o) {
  std::string s = "point " + std::to_string(o.index) + " (" + task.where(o.index) + "): " +
                  std::string(analysis::to_string(static_cast<analysis::Status>(o.status)));
  if (o.status != 0) s += ": " + o.message;
  return s;
}

// The seed a point leaves to its successor in a continuation chain, if any.
const std::vector<double>* seed_of(const Work& w, const PointOutcome& o) {
  return w.task.continuation() && o.status == 0 ? &o.seed : nullptr;
}

// Appends a computed point to the checkpoint, the progress and the run's results.
void record(const PointOutcome& o, bool alone, Work& w) {
  const std::lock_guard<std::mutex> guard(w.lock);
  w.writer.append(encode_frame(o.payload));
  w.progress.point_done(o.status == 0);
  w.fresh.push_back(o);
  if (w.on_point) w.on_point(w.already + w.progress.computed(), w.total);
  if (w.abort_after > 0 && ++w.appended >= w.abort_after) ::raise(SIGKILL);
  if (alone) w.progress.unit_done(point_text(w.task, o));
}

void run_unit(const Unit& unit, Work& w) {
  PointOutcome last;
  const std::vector<double>* seed = nullptr;
  long ok = 0, failed = 0;
  std::string failures;
  for (std::size_t i = unit.first; i < unit.first + unit.count; ++i) {
    const auto it = w.done.find(static_cast<std::int64_t>(i));
    if (it != w.done.end()) {
      seed = seed_of(w, it->second);
      continue;
    }
    if (stopping()) return;
    std::optional<PointOutcome> o = w.task.compute(i, seed);
    if (!o) return;  // interrupted
    (o->status == 0 ? ok : failed)++;
    if (o->status != 0 && failures.empty()) failures = "; first failure: " + point_text(w.task, *o);
    record(*o, unit.count == 1, w);
    last = std::move(*o);
    seed = seed_of(w, last);
  }
  if (unit.count > 1 && ok + failed > 0) {  // a chain done before a resume says nothing
    const std::lock_guard<std::mutex> guard(w.lock);
    w.progress.unit_done("chain of points " + std::to_string(unit.first) + "-" +
                         std::to_string(unit.first + unit.count - 1) + ": " + std::to_string(ok) + " computed ok, " +
                         std::to_string(failed) + " failed" + failures);
  }
}

// Units k0, ... of independent points (fixed seeding), up to task.together() of them: the
// points not done yet, computed together (for a task that computes one at a time, one unit).
void run_together(const Units& units, std::size_t k0, std::size_t count, Work& w) {
  std::vector<std::size_t> indices;
  for (std::size_t k = k0; k < k0 + count; ++k) {
    const Unit unit = units[k];
    for (std::size_t i = unit.first; i < unit.first + unit.count; ++i)
      if (w.done.find(static_cast<std::int64_t>(i)) == w.done.end()) indices.push_back(i);
  }
  if (indices.empty() || stopping()) return;
  const std::optional<std::vector<PointOutcome>> outcomes = w.task.compute_together(indices);
  if (!outcomes) return;  // interrupted
  for (const PointOutcome& o : *outcomes) record(o, true, w);
}

void run_units(const Units& units, Work& w, int threads) {
  // Units of independent points go to the task together() at a time; the units, and so the
  // shards' and ranks' points, stay those of grid.hpp.
  const bool batched = !w.task.continuation();
  const std::size_t per_batch = batched ? std::max<std::size_t>(1, w.task.together()) : 1;
  const long n = static_cast<long>((units.size() + per_batch - 1) / per_batch);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long b = 0; b < n; ++b) {
    try {
      const std::size_t k0 = static_cast<std::size_t>(b) * per_batch;
      if (batched) run_together(units, k0, std::min(per_batch, units.size() - k0), w);
      else run_unit(units[k0], w);
    } catch (const std::exception& e) {  // a checkpoint write failed: stop everyone
      const std::lock_guard<std::mutex> guard(write_failure_lock);
      if (!write_failed.exchange(true)) write_failure = e.what();
    }
  }
}

int sweep(const SweepRequest& req, const PointTask& task, const Mpi& mpi) {
  const Case& c = req.config;
  const std::string name = "tether " + task.command();
  Units units = task.units();
  if (req.shard) units = units.deal(req.shard->index - 1, req.shard->count);
  std::size_t scope_points = 0;
  for (std::size_t k = 0; k < units.size(); ++k) scope_points += units[k].count;

  const CheckpointHeader header = task.checkpoint_header();
  const bool root = mpi.rank() == 0;
  const bool talk = root && !req.quiet;
  check_output_path(req.output, req.force);

  // Checkpoints: read them all (every rank, before anyone writes), or clear them.
  std::map<std::int64_t, PointOutcome> done;
  std::size_t own_keep = 0;
  const std::vector<std::string> files = checkpoint_files(req.output);
  if (!req.resume && !files.empty()) {
    if (!req.force)
      throw OutputError("checkpoint " + files.front() + " exists (an interrupted sweep); pass --resume to continue it, "
                        "or --force to start over");
    mpi.barrier();
    if (root)
      for (const std::string& f : files) std::filesystem::remove(f);
  }
  if (req.resume) {
    for (const std::string& f : files) {
      std::vector<PointOutcome> records;
      const CheckpointScan scan = scan_checkpoint(
          f, header, [&](const char* data, std::size_t size) { records.push_back(task.decode(data, size)); });
      for (const PointOutcome& o : records)
        if (!o.fits || o.index < 0 || o.index >= header.points) throw misfit_record(f, o.index);
      if (talk)
        for (const std::string& warning : scan.warnings) std::fprintf(stderr, "%s: %s\n", name.c_str(), warning.c_str());
      if (f == checkpoint_path(req.output, mpi.rank())) own_keep = scan.valid_bytes;
      for (PointOutcome& o : records) done.emplace(o.index, std::move(o));
    }
    if (talk && files.empty()) std::fprintf(stderr, "%s: no checkpoint to resume; starting afresh\n", name.c_str());
  }
  mpi.barrier();

  // Points already done count only where there are checkpoints; the units are dealt to the
  // ranks as in the first run (a unit done already is skipped point by point in run_unit).
  const auto done_in = [&done](const Unit& u) {
    std::size_t have = 0;
    if (!done.empty())
      for (std::size_t i = u.first; i < u.first + u.count; ++i) have += done.count(static_cast<std::int64_t>(i));
    return have;
  };
  std::size_t already = 0;
  for (std::size_t k = 0; k < units.size() && !done.empty(); ++k) already += done_in(units[k]);
  const Units mine = units.deal(mpi.rank(), mpi.size());
  std::size_t my_points = 0, my_done = 0;
  for (std::size_t k = 0; k < mine.size() && mpi.size() > 1; ++k) {
    my_points += mine[k].count;
    my_done += done_in(mine[k]);
  }
  const int threads = req.threads > 0 ? req.threads : omp_get_max_threads();
  if (talk && req.resume && already > 0)
    std::fprintf(stderr, "%s: resuming: %zu of %zu points already done\n", name.c_str(), already, scope_points);

  CheckpointWriter writer(checkpoint_path(req.output, mpi.rank()), header, own_keep);
  const std::string prefix = mpi.size() > 1 ? name + " [rank " + std::to_string(mpi.rank()) + "/" +
                                                  std::to_string(mpi.size()) + "]: "
                                            : name + ": ";
  // One process shows the whole sweep; under MPI each rank shows its own share.
  if (mpi.size() == 1) {
    my_points = scope_points;
    my_done = already;
  }
  Progress progress(my_points, my_done, req.quiet || (!root && ::isatty(STDERR_FILENO)), prefix);
  std::vector<PointOutcome> fresh;
  std::mutex lock;
  const char* abort_env = std::getenv("TETHER_SWEEP_ABORT_AFTER");
  Work work{task, done, writer, progress, fresh, lock, abort_env ? std::atol(abort_env) : 0,
            req.on_point, my_points, my_done};
  const StopOnSignal stop_on_signal;
  write_failed.store(false);  // a library may run several sweeps in one process
  Eigen::setNbThreads(1);
  run_units(mine, work, threads);
  progress.finish();
  writer.sync();

  if (mpi.max(write_failed.load() ? 1 : 0) != 0) {
    const std::string why = write_failed.load() ? write_failure : "another rank's checkpoint write failed";
    throw WriteError(why + "; the " + std::to_string(fresh.size()) + " points computed before it are kept in " +
                     writer.path() + ": free some space and run the same command with --resume to finish");
  }
  const int sig = mpi.max(stop_signal());
  if (sig != 0) {  // said even with --quiet: it is why the run ended
    std::fprintf(stderr,
                   "%sinterrupted (signal %d); %zu points computed in this run are kept with the others in %s; "
                 "run the same command with --resume to finish\n",
                 prefix.c_str(), sig, fresh.size(), writer.path().c_str());
    return 128 + sig;
  }

  // Everything to rank 0, which writes the file.
  std::string bytes;
  for (const PointOutcome& o : fresh) bytes += encode_frame(o.payload);
  const std::string all = mpi.gather(bytes);
  const long computed = mpi.sum(static_cast<long>(fresh.size()));
  if (!root) return 0;
  std::size_t offset = 0;
  bool truncated = false;
  std::map<std::int64_t, PointOutcome> results = std::move(done);
  decode_frames(all, offset, truncated, "the ranks' results", [&](const char* data, std::size_t size) {
    PointOutcome o = task.decode(data, size);
    results.emplace(o.index, std::move(o));
  });
  if (truncated) throw CheckpointError("the ranks' results arrived incomplete");
  std::vector<PointOutcome> records;
  for (std::size_t k = 0; k < units.size(); ++k) {
    const Unit u = units[k];
    for (std::size_t i = u.first; i < u.first + u.count; ++i) {
      const auto it = results.find(static_cast<std::int64_t>(i));
      if (it == results.end()) throw CheckpointError("point " + std::to_string(i) + " was never computed");
      records.push_back(it->second);
    }
  }
  std::sort(records.begin(), records.end(),
            [](const PointOutcome& a, const PointOutcome& b) { return a.index < b.index; });
  std::size_t failed = 0;
  for (const PointOutcome& r : records) failed += r.status != 0;

  const std::string model = c.model.type == ModelType::reduced ? "reduced" : "full";
  {
    ResultFile out(req.output, req.force);
    out.write_provenance({req.command_line, model});
    out.write_parameters(c);
    task.write(out, records, req.shard ? req.shard->text() : "1/1");
    out.commit();
  }
  for (const std::string& f : checkpoint_files(req.output)) std::filesystem::remove(f);
  if (!req.quiet) {
    std::printf("%s: %s model, %zu points of %s%s (%zu ok, %zu failed), %zu computed in %.1f s on %d "
                "thread%s x %d rank%s -> %s\n",
                name.c_str(), model.c_str(), records.size(), task.grid_text().c_str(),
                req.shard ? (", shard " + req.shard->text()).c_str() : "", records.size() - failed, failed,
                static_cast<std::size_t>(computed), progress.elapsed(), threads, threads == 1 ? "" : "s", mpi.size(),
                mpi.size() == 1 ? "" : "s", req.output.c_str());
    WorkCounters total;
    for (const PointOutcome& r : records) total += r.work;
    const std::string group = task.group();
    std::printf("  work over the %zu points: %s (%s; per point in %s/rhs_calls, ...)\n", records.size(),
                to_string(total).c_str(), c.integrator.stepper.c_str(), group.c_str());
    if (failed) std::printf("  failed points are listed in %s/status and %s/message\n", group.c_str(), group.c_str());
  }
  return 0;
}

}  // namespace

int run_sweep(const SweepRequest& request, const PointTask& task) {
  const Mpi mpi;
  try {
    return sweep(request, task, mpi);
  } catch (const std::exception& e) {
    if (mpi.size() <= 1) throw;
    // One rank's failure would leave the others waiting in a collective call.
    std::fprintf(stderr, "tether %s [rank %d]: error: %s\n", task.command().c_str(), mpi.rank(), e.what());
    mpi.abort(2);
  }
}

}  // namespace tether::sweep
