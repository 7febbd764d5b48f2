#pragma once
// What a sweep computes at each grid point: the point task that the sweep driver
// (driver.hpp) runs over its grid, on threads, ranks and shards, with checkpoints and resume.
//
// The driver knows a point only as a PointOutcome: its grid index, status and message, its
// work counters, its continuation seed, and the task's own record as payload bytes (the
// checkpoint's payload, checkpoint.hpp). The task computes a point's record, decodes a
// payload back into an outcome (from a checkpoint or another rank), and writes the result
// file's group from all the points' payloads. So the driver never sees a task's record type,
// and a task never sees threads, ranks, shards, checkpoints or signals.
//
// Tasks: the orbit diagram of `tether bifurcation` (orbit_diagram_task.hpp) and the
// chaos-indicator map of `tether map` (map_task.hpp).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "checkpoint.hpp"
#include "grid.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/system.hpp"

namespace tether::sweep {

struct PointOutcome {
  std::int64_t index = -1;   // grid index
  std::int32_t status = 0;   // analysis::Status as an integer (0 = ok)
  std::string message;
  WorkCounters work;
  std::vector<double> seed;  // the continuation seed for the next point of a chain (empty: none)
  std::string payload;       // the task's record, as in the checkpoint
  bool fits = true;          // false: a decoded record that does not fit the sweep (its shape)
};

class PointTask {
 public:
  virtual ~PointTask() = default;
  // The command, in messages ("tether <command>: ...") and the checkpoint's first line.
  virtual std::string command() const = 0;
  // Grid points; the work units over them (grid.hpp), which fix the results' bits.
  virtual std::size_t size() const = 0;
  virtual Units units() const = 0;
  // Whether a unit's points are seeded from their predecessor's outcome.seed.
  virtual bool continuation() const = 0;
  // Identifies the sweep (case, grid and record shape): a checkpoint for another is refused.
  virtual CheckpointHeader checkpoint_header() const = 0;
  // "orbit.eccentricity = 0.04": where point i lies, in progress and failure messages.
  virtual std::string where(std::int64_t index) const = 0;
  // The grid, in the final summary ("6 points of orbit.eccentricity"), and the file's group.
  virtual std::string grid_text() const = 0;
  virtual std::string group() const = 0;
  // Computes point i, seeded (continuation) by its predecessor's seed or from the case
  // (nullptr). Returns nothing when interrupted (stopping()): such a point is never recorded.
  virtual std::optional<PointOutcome> compute(std::size_t index, const std::vector<double>* seed) const = 0;
  // How many independent points (no continuation) the task computes at once, and their
  // computation: the driver hands it the points of up to together() consecutive units, and
  // a point's result does not depend on which points it is computed with (the reduced
  // model's lanes, orbit_diagram_task.hpp). By default one by one, as compute. Nothing when
  // interrupted.
  virtual std::size_t together() const { return 1; }
  virtual std::optional<std::vector<PointOutcome>> compute_together(const std::vector<std::size_t>& indices) const {
    std::vector<PointOutcome> out;
    for (const std::size_t i : indices) {
      std::optional<PointOutcome> o = compute(i, nullptr);
      if (!o) return std::nullopt;
      out.push_back(std::move(*o));
    }
    return out;
  }
  // An outcome from its payload; throws CheckpointError when the payload does not decode.
  virtual PointOutcome decode(const char* payload, std::size_t size) const = 0;
  // Writes the task's group into `out` from every point's outcome, sorted by index; `shard`
  // is "K/N" ("1/1" for a whole sweep).
  virtual void write(ResultFile& out, const std::vector<PointOutcome>& points, const std::string& shard) const = 0;
};

// Whether the sweep is stopping (a signal, or a checkpoint write that failed): a task's
// integrations end within one step once it is true (Interruptible) and the point is dropped.
bool stopping();

// A model, made interruptible: once stopping(), the next RHS call throws std::domain_error,
// which the integrator turns into an IntegrationError, so points in flight end within one
// step. One relaxed atomic load per RHS call is free next to the RHS itself. It forwards the
// model's section and its step limit, reference spectrum (the stability limit), state check,
// switches, Jacobian and solver of W (rodas) and Jacobian products (tangent flows).
template <class M>
struct Interruptible {
  const M* model;
  using ShiftedSolver = ForwardedShiftedSolver<Interruptible, M>;
  Eigen::Index dimension() const { return model->dimension(); }
  void operator()(const State& x, State& dxdt, double t) const {
    if (stopping()) throw std::domain_error("interrupted by a signal");
    (*model)(x, dxdt, t);
  }
  double section(const State& x, double t) const { return model->section(x, t); }
  double section_step_limit() const
    requires HasSectionStepLimit<M>
  {
    return model->section_step_limit();
  }
  const Eigen::VectorXcd& reference_spectrum() const
    requires HasReferenceSpectrum<M>
  {
    return model->reference_spectrum();
  }
  auto switches(const State& x) const
    requires HasSwitches<M>
  {
    return model->switches(x);
  }
  std::string check_state(const State& x, double t) const
    requires HasStateCheck<M>
  {
    return model->check_state(x, t);
  }
  auto jacobian(const State& x, double t) const
    requires HasJacobian<M>
  {
    return model->jacobian(x, t);
  }
  void jacobian_product(const State& x, double t, const Eigen::Ref<const Matrix>& v, Eigen::Ref<Matrix> jv) const
    requires HasJacobianProduct<M>
  {
    model->jacobian_product(x, t, v, jv);
  }
  void transposed_jacobian_product(const State& x, double t, const Eigen::Ref<const Matrix>& vt,
                                   Eigen::Ref<Matrix> jvt) const
    requires HasTransposedJacobianProduct<M>
  {
    model->transposed_jacobian_product(x, t, vt, jvt);
  }
};

}  // namespace tether::sweep
