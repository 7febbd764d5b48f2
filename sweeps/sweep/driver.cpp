#include "driver.hpp"

#include <omp.h>
#include <signal.h>
#include <unistd.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <utility>
#include <mutex>
#include <stdexcept>
#include <vector>

#ifdef TETHER_WITH_MPI
#include <mpi.h>
#endif

#include "../cli/command_line.hpp"
#include "bifurcation_file.hpp"
#include "checkpoint.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/orbit_diagram.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

namespace tether::sweep {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// ---- interruption -----------------------------------------------------------------------
// SIGINT/SIGTERM while the points run: interrupt.hpp's StopOnSignal, polled by stopping().

// A checkpoint write that failed (a full disk): it stops every worker as a signal does, but
// the run then ends as a failed run, not as an interrupted one.
std::atomic<bool> write_failed{false};
std::mutex write_failure_lock;
std::string write_failure;

bool stopping() { return stop_requested() || write_failed.load(std::memory_order_relaxed); }

// The model, made interruptible: once a signal has arrived the next RHS call throws
// std::domain_error, which the integrator turns into an IntegrationError, so points in
// flight end within one step. They are then discarded, never recorded. One relaxed
// atomic load per RHS call is free next to the RHS itself.
template <class M>
struct Interruptible {
  const M* model;
  Eigen::Index dimension() const { return model->dimension(); }
  void operator()(const State& x, State& dxdt, double t) const {
    if (stopping()) throw std::domain_error("interrupted by a signal");
    (*model)(x, dxdt, t);
  }
  double section(const State& x, double t) const { return model->section(x, t); }
  std::string check_state(const State& x, double t) const
    requires HasStateCheck<M>
  {
    return model->check_state(x, t);
  }
  auto jacobian(const State& x, double t) const  // for integrator.stepper = rodas
    requires HasJacobian<M>
  {
    return model->jacobian(x, t);
  }
};

// ---- per-model pieces ---------------------------------------------------------------------

double period_of(const ReducedModel& m) { return m.orbital_period(); }
double period_of(const FullModel& m) { return m.parameters().orbit.period(); }

// Continuation seeds (driver.hpp): the previous point's state at a perigee passage, carried
// into this point's model at its perigee, t = 0. `fresh` is this model's own initial state.
State carry_over(const ReducedModel&, const State& fresh, const State& previous) {
  State x = fresh;             // ν = ν0 = 0 (perigee) when e > 0
  x.head(4) = previous.head(4);  // (x, ẋ, y, ẏ) in the orbital frame
  return x;
}

State carry_over(const FullModel& m, const State& fresh, const State& previous) {
  if (previous.size() != fresh.size()) return fresh;
  using Mat3 = Eigen::Matrix3d;
  // M's orbital frame (x = y × z, y = r̂, z = ĥ) as matrix columns, and its angular velocity h/r².
  const auto frame = [&](const State& s, Mat3& R, Vec3& omega) {
    const Vec3 r = s.segment<3>(0), v = s.segment<3>(m.velocity_index(0));
    const Vec3 h = r.cross(v);
    const Vec3 y = r.normalized(), z = h.normalized();
    R.col(0) = y.cross(z);
    R.col(1) = y;
    R.col(2) = z;
    omega = h / r.squaredNorm();
  };
  Mat3 R_old, R_new;
  Vec3 w_old, w_new;
  frame(previous, R_old, w_old);
  frame(fresh, R_new, w_new);
  State x = fresh;
  for (int i = 1; i < m.node_count(); ++i) {
    const Vec3 rho = previous.segment<3>(FullModel::position_index(i));
    const Vec3 rho_dot = previous.segment<3>(m.velocity_index(i));
    const Vec3 p = R_old.transpose() * rho;                              // orbital-frame position
    const Vec3 u = R_old.transpose() * (rho_dot - w_old.cross(rho));     // velocity seen in the frame
    const Vec3 rho_new = R_new * p;
    x.segment<3>(FullModel::position_index(i)) = rho_new;
    x.segment<3>(m.velocity_index(i)) = R_new * u + w_new.cross(rho_new);
  }
  const Eigen::Index temperatures = x.size() - 6 * m.node_count();
  if (temperatures > 0) x.tail(temperatures) = previous.tail(temperatures);
  return x;
}

const auto pitch_observable = [](const auto& sys, const State& x, double t) -> Eigen::VectorXd {
  Eigen::VectorXd v(2);
  v[0] = sys.model->pitch(x, t);
  v[1] = sys.model->pitch_rate(x, t);
  return v;
};

struct Outcome {
  PointRecord record;
  bool interrupted = false;
};

template <class Model>
Outcome compute_point(const Case& base, const Grid& grid, std::size_t index, const std::vector<double>* seed) {
  Outcome out;
  PointRecord& r = out.record;
  r.index = static_cast<std::int64_t>(index);
  r.parameter = grid.value(index);
  const auto n = static_cast<std::size_t>(base.analysis.samples);
  r.time.assign(n, nan);
  r.pitch.assign(n, nan);
  r.pitch_rate.assign(n, nan);
  try {
    const Case c = point_case(base, grid, index);
    const Model model = Model::from_case(c);
    const double period = period_of(model);
    r.orbital_period = period;
    const Interruptible<Model> sys{&model};
    State x0 = model.initial_state(c.initial.pitch, c.initial.pitch_rate);
    if (seed && !seed->empty())
      x0 = carry_over(model, x0, Eigen::Map<const State>(seed->data(), static_cast<Eigen::Index>(seed->size())));
    analysis::OrbitDiagramOptions options;
    options.transient_crossings = c.analysis.transient_orbits;
    options.samples = c.analysis.samples;
    options.max_duration = 1.5 * static_cast<double>(c.analysis.transient_orbits + c.analysis.samples + 2) * period;
    const IntegratorSettings settings = integrator_settings(c);
    const analysis::OrbitDiagramPoint p =
        analysis::orbit_diagram_point(sys, r.parameter, x0, 0.0, pitch_observable, settings, options);
    r.work = p.work;
    if (stopping()) {
      out.interrupted = true;
      return out;
    }
    r.status = static_cast<std::int32_t>(p.status);
    r.recorded = p.recorded;
    if (p.status != analysis::Status::ok) r.message = p.message;
    for (Eigen::Index k = 0; k < std::min<Eigen::Index>(p.samples.rows(), static_cast<Eigen::Index>(n)); ++k) {
      r.time[static_cast<std::size_t>(k)] = p.times[k];
      r.pitch[static_cast<std::size_t>(k)] = p.samples(k, 0);
      r.pitch_rate[static_cast<std::size_t>(k)] = p.samples(k, 1);
    }
    if (p.status == analysis::Status::ok) r.final_state.assign(p.final_state.data(), p.final_state.data() + p.final_state.size());
    if (p.status == analysis::Status::ok && c.analysis.lyapunov) {
      analysis::TwoTrajectoryOptions lo;
      lo.total_time = c.analysis.lyapunov_time > 0.0 ? c.analysis.lyapunov_time : 200.0 * period;
      lo.renormalisation_interval =
          c.analysis.renormalisation_interval > 0.0 ? c.analysis.renormalisation_interval : period / 20.0;
      lo.history_stride = std::numeric_limits<long>::max();  // only the final value is kept
      const analysis::LyapunovResult l =
          analysis::largest_lyapunov_two_trajectory(sys, p.final_state, p.final_time, settings, lo);
      r.work += l.work;
      if (stopping()) {
        out.interrupted = true;
        return out;
      }
      if (l.status == analysis::Status::ok && l.exponents.size() > 0) r.lyapunov = l.exponents[0];
      else r.message = "lyapunov exponent: " + std::string(analysis::to_string(l.status)) + ": " + l.message;
    }
  } catch (const std::exception& e) {
    if (stopping()) {
      out.interrupted = true;
      return out;
    }
    r.status = static_cast<std::int32_t>(analysis::Status::invalid_argument);
    r.message = e.what();
  }
  return out;
}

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
  const Case& base;
  const Grid& grid;
  bool continuation;
  const std::map<std::int64_t, PointRecord>& done;  // from checkpoints; read-only while running
  CheckpointWriter& writer;
  Progress& progress;
  std::vector<PointRecord>& fresh;  // computed in this run
  std::mutex& lock;
  long abort_after;  // test hook: SIGKILL ourselves after this many records (0: never)
  const PointCallback& on_point;
  std::size_t total, already;  // as in Progress: the points this process shows
  long appended = 0;
};

std::string point_text(const Grid& g, const PointRecord& r) {
  char value[32];
  std::snprintf(value, sizeof value, "%.6g", r.parameter);
  std::string s = "point " + std::to_string(r.index) + " (" + g.parameter + " = " + value + "): " +
                  std::string(analysis::to_string(static_cast<analysis::Status>(r.status)));
  if (r.status != 0) s += ": " + r.message;
  return s;
}

template <class Model>
void run_unit(const Unit& unit, Work& w) {
  PointRecord last;
  const std::vector<double>* seed = nullptr;
  long ok = 0, failed = 0;
  std::string failures;
  for (std::size_t i = unit.first; i < unit.first + unit.count; ++i) {
    const auto it = w.done.find(static_cast<std::int64_t>(i));
    if (it != w.done.end()) {
      seed = w.continuation && it->second.status == 0 ? &it->second.final_state : nullptr;
      continue;
    }
    if (stopping()) return;
    Outcome o = compute_point<Model>(w.base, w.grid, i, seed);
    if (o.interrupted) return;
    (o.record.status == 0 ? ok : failed)++;
    if (o.record.status != 0 && failures.empty()) failures = "; first failure: " + point_text(w.grid, o.record);
    {
      const std::lock_guard<std::mutex> guard(w.lock);
      w.writer.append(o.record);
      w.progress.point_done(o.record.status == 0);
      w.fresh.push_back(o.record);
      if (w.on_point) w.on_point(w.already + w.progress.computed(), w.total);
      if (w.abort_after > 0 && ++w.appended >= w.abort_after) ::raise(SIGKILL);
      if (unit.count == 1) w.progress.unit_done(point_text(w.grid, o.record));
    }
    last = std::move(o.record);
    seed = w.continuation && last.status == 0 ? &last.final_state : nullptr;
  }
  if (unit.count > 1 && ok + failed > 0) {  // a chain done before a resume says nothing
    const std::lock_guard<std::mutex> guard(w.lock);
    w.progress.unit_done("chain of points " + std::to_string(unit.first) + "-" +
                         std::to_string(unit.first + unit.count - 1) + ": " + std::to_string(ok) + " computed ok, " +
                         std::to_string(failed) + " failed" + failures);
  }
}

template <class Model>
void run_units(const Units& units, Work& w, int threads) {
  const long n = static_cast<long>(units.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long u = 0; u < n; ++u) {
    try {
      run_unit<Model>(units[static_cast<std::size_t>(u)], w);
    } catch (const std::exception& e) {  // a checkpoint write failed: stop everyone
      const std::lock_guard<std::mutex> guard(write_failure_lock);
      if (!write_failed.exchange(true)) write_failure = e.what();
    }
  }
}

int sweep(const SweepRequest& req, const Mpi& mpi) {
  const Case& c = req.config;
  const Grid grid = make_grid(c);
  const bool continuation = c.analysis.seeding == "continuation";
  Units units = work_units(c, grid.size());
  if (req.shard) units = units.deal(req.shard->index - 1, req.shard->count);
  std::size_t scope_points = 0;
  for (std::size_t k = 0; k < units.size(); ++k) scope_points += units[k].count;

  const CheckpointHeader header{case_hash(c, grid), static_cast<std::int64_t>(grid.size()),
                                c.analysis.samples};
  const bool root = mpi.rank() == 0;
  const bool talk = root && !req.quiet;
  check_output_path(req.output, req.force);

  // Checkpoints: read them all (every rank, before anyone writes), or clear them.
  std::map<std::int64_t, PointRecord> done;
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
      CheckpointContents contents = read_checkpoint(f, header);
      if (talk)
        for (const std::string& warning : contents.warnings) std::fprintf(stderr, "tether bifurcation: %s\n", warning.c_str());
      if (f == checkpoint_path(req.output, mpi.rank())) own_keep = contents.valid_bytes;
      for (PointRecord& r : contents.records) done.emplace(r.index, std::move(r));
    }
    if (talk && files.empty()) std::fprintf(stderr, "tether bifurcation: no checkpoint to resume; starting afresh\n");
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
    std::fprintf(stderr, "tether bifurcation: resuming: %zu of %zu points already done\n", already, scope_points);

  CheckpointWriter writer(checkpoint_path(req.output, mpi.rank()), header, own_keep);
  const std::string prefix =
      mpi.size() > 1 ? "tether bifurcation [rank " + std::to_string(mpi.rank()) + "/" + std::to_string(mpi.size()) + "]: "
                     : "tether bifurcation: ";
  // One process shows the whole sweep; under MPI each rank shows its own share.
  if (mpi.size() == 1) {
    my_points = scope_points;
    my_done = already;
  }
  Progress progress(my_points, my_done, req.quiet || (!root && ::isatty(STDERR_FILENO)), prefix);
  std::vector<PointRecord> fresh;
  std::mutex lock;
  const char* abort_env = std::getenv("TETHER_SWEEP_ABORT_AFTER");
  Work work{c, grid, continuation, done, writer, progress, fresh, lock, abort_env ? std::atol(abort_env) : 0,
            req.on_point, my_points, my_done};
  const StopOnSignal stop_on_signal;
  write_failed.store(false);  // a library may run several sweeps in one process
  Eigen::setNbThreads(1);
  if (c.model.type == ModelType::reduced) run_units<ReducedModel>(mine, work, threads);
  else run_units<FullModel>(mine, work, threads);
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
  for (const PointRecord& r : fresh) bytes += encode_record(r);
  const std::string all = mpi.gather(bytes);
  const long computed = mpi.sum(static_cast<long>(fresh.size()));
  if (!root) return 0;
  std::size_t offset = 0;
  bool truncated = false;
  std::vector<PointRecord> gathered = decode_records(all, offset, truncated, "the ranks' results");
  if (truncated) throw CheckpointError("the ranks' results arrived incomplete");
  std::map<std::int64_t, PointRecord> results = std::move(done);
  for (PointRecord& r : gathered) results.emplace(r.index, std::move(r));
  std::vector<PointRecord> records;
  for (std::size_t k = 0; k < units.size(); ++k) {
    const Unit u = units[k];
    for (std::size_t i = u.first; i < u.first + u.count; ++i) {
      const auto it = results.find(static_cast<std::int64_t>(i));
      if (it == results.end()) throw CheckpointError("point " + std::to_string(i) + " was never computed");
      records.push_back(it->second);
    }
  }
  std::sort(records.begin(), records.end(), [](const PointRecord& a, const PointRecord& b) { return a.index < b.index; });
  std::size_t failed = 0;
  for (const PointRecord& r : records) failed += r.status != 0;

  const KeySpec* key = find_key(grid.parameter);
  SweepMeta meta;
  meta.parameter = grid.parameter;
  meta.units = key->unit;
  meta.long_name = key->meaning;
  meta.case_hash = header.case_hash;
  meta.points = header.points;
  meta.samples = header.samples;
  meta.shard = req.shard ? req.shard->text() : "1/1";
  meta.seeding = c.analysis.seeding;
  meta.continuation_block = c.analysis.continuation_block;
  meta.transient_orbits = c.analysis.transient_orbits;
  meta.lyapunov = c.analysis.lyapunov;
  const std::string model = c.model.type == ModelType::reduced ? "reduced" : "full";
  {
    ResultFile out(req.output, req.force);
    out.write_provenance({req.command_line, model});
    out.write_parameters(c);
    write_bifurcation(out, meta, records);
    out.commit();
  }
  for (const std::string& f : checkpoint_files(req.output)) std::filesystem::remove(f);
  if (!req.quiet) {
    std::printf("tether bifurcation: %s model, %zu points of %s%s (%zu ok, %zu failed), %zu computed in %.1f s on %d "
                "thread%s x %d rank%s -> %s\n",
                model.c_str(), records.size(), grid.parameter.c_str(),
                req.shard ? (", shard " + req.shard->text()).c_str() : "", records.size() - failed, failed,
                static_cast<std::size_t>(computed), progress.elapsed(), threads, threads == 1 ? "" : "s", mpi.size(),
                mpi.size() == 1 ? "" : "s", req.output.c_str());
    WorkCounters total;
    for (const PointRecord& r : records) total += r.work;
    std::printf("  work over the %zu points: %s (%s; per point in /bifurcation/rhs_calls, ...)\n", records.size(),
                to_string(total).c_str(), c.integrator.stepper.c_str());
    if (failed) std::printf("  failed points are listed in /bifurcation/status and /bifurcation/message\n");
  }
  return 0;
}

}  // namespace

int run_sweep(const SweepRequest& request) {
  const Mpi mpi;
  try {
    return sweep(request, mpi);
  } catch (const std::exception& e) {
    if (mpi.size() <= 1) throw;
    // One rank's failure would leave the others waiting in a collective call.
    std::fprintf(stderr, "tether bifurcation [rank %d]: error: %s\n", mpi.rank(), e.what());
    mpi.abort(2);
  }
}

}  // namespace tether::sweep
