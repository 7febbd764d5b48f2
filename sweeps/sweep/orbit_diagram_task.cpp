#include "orbit_diagram_task.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <limits>

#include "bifurcation_file.hpp"
#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/orbit_diagram.hpp"
#include "tether/analysis/orbit_diagram_lanes.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

namespace tether::sweep {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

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

// A point's record before its integration: index, parameter, NaN samples.
PointRecord empty_record(const Case& base, const Grid& grid, std::size_t index) {
  PointRecord r;
  r.index = static_cast<std::int64_t>(index);
  r.parameter = grid.value(index);
  const auto n = static_cast<std::size_t>(base.analysis.samples);
  r.time.assign(n, nan);
  r.pitch.assign(n, nan);
  r.pitch_rate.assign(n, nan);
  return r;
}

analysis::OrbitDiagramOptions diagram_options(const Case& c, double period) {
  analysis::OrbitDiagramOptions options;
  options.transient_crossings = c.analysis.transient_orbits;
  options.samples = c.analysis.samples;
  options.max_duration = 1.5 * static_cast<double>(c.analysis.transient_orbits + c.analysis.samples + 2) * period;
  return options;
}

// The record from the point's diagram, then, with analysis.lyapunov, its exponent. False when
// the sweep stopped while it ran.
template <class Model>
bool complete_record(PointRecord& r, const Case& c, const Interruptible<Model>& sys,
                     const analysis::OrbitDiagramPoint& p) {
  r.work = p.work;
  if (stopping()) return false;
  r.status = static_cast<std::int32_t>(p.status);
  r.recorded = p.recorded;
  if (p.status != analysis::Status::ok) r.message = p.message;
  for (Eigen::Index k = 0; k < std::min<Eigen::Index>(p.samples.rows(), static_cast<Eigen::Index>(r.time.size())); ++k) {
    r.time[static_cast<std::size_t>(k)] = p.times[k];
    r.pitch[static_cast<std::size_t>(k)] = p.samples(k, 0);
    r.pitch_rate[static_cast<std::size_t>(k)] = p.samples(k, 1);
  }
  if (p.status == analysis::Status::ok) r.final_state.assign(p.final_state.data(), p.final_state.data() + p.final_state.size());
  if (p.status == analysis::Status::ok && c.analysis.lyapunov) {
    const double period = r.orbital_period;
    analysis::TwoTrajectoryOptions lo;
    lo.total_time = lyapunov_duration(c, period);
    lo.renormalisation_interval = renormalisation_interval(c, period);
    lo.history_stride = std::numeric_limits<long>::max();  // only the final value is kept
    const analysis::LyapunovResult l =
        analysis::largest_lyapunov_two_trajectory(sys, p.final_state, p.final_time, integrator_settings(c), lo);
    r.work += l.work;
    if (stopping()) return false;
    if (l.status == analysis::Status::ok && l.exponents.size() > 0) r.lyapunov = l.exponents[0];
    else r.message = "lyapunov exponent: " + std::string(analysis::to_string(l.status)) + ": " + l.message;
  }
  return true;
}

void record_failure(PointRecord& r, const std::exception& e) {
  r.status = static_cast<std::int32_t>(analysis::Status::invalid_argument);
  r.message = e.what();
}

// The point's record, or nothing when the sweep stopped while it ran.
template <class Model>
std::optional<PointRecord> compute_point(const Case& base, const Grid& grid, std::size_t index,
                                         const std::vector<double>* seed) {
  PointRecord r = empty_record(base, grid, index);
  try {
    const Case c = point_case(base, grid, index);
    const Model model = Model::from_case(c);
    r.orbital_period = period_of(model);
    const Interruptible<Model> sys{&model};
    static_assert(HasSectionStepLimit<Interruptible<Model>>, "the scan's step limit must reach the integrator");
    static_assert(HasShiftedSolver<Interruptible<Model>> == HasShiftedSolver<Model>, "and rodas its solver of W");
    static_assert(HasReferenceSpectrum<Interruptible<Model>> == HasReferenceSpectrum<Model>, "and the stability limit");
    State x0 = model.initial_state(c.initial.pitch, c.initial.pitch_rate);
    if (seed && !seed->empty())
      x0 = carry_over(model, x0, Eigen::Map<const State>(seed->data(), static_cast<Eigen::Index>(seed->size())));
    const analysis::OrbitDiagramPoint p = analysis::orbit_diagram_point(
        sys, r.parameter, x0, 0.0, pitch_observable, integrator_settings(c), diagram_options(c, r.orbital_period));
    if (!complete_record(r, c, sys, p)) return std::nullopt;
  } catch (const std::exception& e) {
    if (stopping()) return std::nullopt;
    record_failure(r, e);
  }
  return r;
}

// Up to four reduced-model points in the lanes of one integration (orbit_diagram_lanes.hpp),
// each with its own case. A point whose case is rejected is recorded as compute_point records
// it; one on a circular orbit (whose ν is not a state) goes through compute_point, and so do
// all of them if the lanes' integration throws. A point's result does not depend on which
// points share its lanes. Nothing when the sweep stopped.
std::optional<std::vector<PointRecord>> compute_lanes(const Case& base, const Grid& grid,
                                                      const std::vector<std::size_t>& indices) {
  if (indices.size() > static_cast<std::size_t>(lane_count)) throw std::logic_error("compute_lanes: too many points");
  struct Point {
    PointRecord record;
    std::optional<Case> c;
    std::optional<ReducedModel> model;
    Interruptible<ReducedModel> sys{};
    bool in_lanes = false;
  };
  std::vector<Point> points(indices.size());  // sized once: sys points into model
  std::array<const ReducedModel*, lane_count> models{};
  std::array<const Interruptible<ReducedModel>*, lane_count> systems{};
  std::array<double, lane_count> parameters{};
  std::array<State, lane_count> x0;
  std::array<IntegratorSettings, lane_count> settings;
  std::array<analysis::OrbitDiagramOptions, lane_count> options;
  std::array<Point*, lane_count> lane_point{};
  int used = 0;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    Point& p = points[k];
    p.record = empty_record(base, grid, indices[k]);
    try {
      p.c.emplace(point_case(base, grid, indices[k]));
      p.model.emplace(ReducedModel::from_case(*p.c));
      p.record.orbital_period = p.model->orbital_period();
      p.sys.model = &*p.model;
      p.in_lanes = p.model->dimension() == ReducedModelLanes::dimension;
      if (!p.in_lanes) continue;
      models[used] = &*p.model;
      systems[used] = &p.sys;
      parameters[used] = p.record.parameter;
      x0[used] = p.model->initial_state(p.c->initial.pitch, p.c->initial.pitch_rate);
      settings[used] = integrator_settings(*p.c);
      options[used] = diagram_options(*p.c, p.record.orbital_period);
      lane_point[used++] = &p;
    } catch (const std::exception& e) {
      if (stopping()) return std::nullopt;
      record_failure(p.record, e);
      p.model.reset();
      p.in_lanes = false;
    }
  }
  if (used > 0) {
    for (int i = used; i < lane_count; ++i) models[i] = models[0];  // the RHS of an unused lane
    try {
      const std::array<analysis::OrbitDiagramPoint, lane_count> diagram =
          analysis::orbit_diagram_lanes(ReducedModelLanes(models), systems, parameters, x0, 0.0, pitch_observable,
                                        settings, options, [] { return stopping(); });
      for (int i = 0; i < used; ++i) {
        Point& p = *lane_point[i];
        try {
          if (!complete_record(p.record, *p.c, p.sys, diagram[i])) return std::nullopt;
        } catch (const std::exception& e) {  // the point's exponent, as compute_point records it
          if (stopping()) return std::nullopt;
          record_failure(p.record, e);
        }
      }
    } catch (const std::exception&) {  // then each point alone, which records its own failure
      if (stopping()) return std::nullopt;
      for (int i = 0; i < used; ++i) lane_point[i]->in_lanes = false;
    }
  }
  std::vector<PointRecord> records;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (points[k].model && !points[k].in_lanes) {
      std::optional<PointRecord> r = compute_point<ReducedModel>(base, grid, indices[k], nullptr);
      if (!r) return std::nullopt;
      records.push_back(std::move(*r));
    } else {
      records.push_back(std::move(points[k].record));
    }
  }
  return records;
}

PointOutcome outcome(PointRecord r, const CheckpointHeader& header) {
  PointOutcome o;
  o.index = r.index;
  o.status = r.status;
  o.message = r.message;
  o.work = r.work;
  o.fits = fits(r, header);
  o.payload = encode_payload(r);
  o.seed = std::move(r.final_state);
  return o;
}

}  // namespace

OrbitDiagramTask::OrbitDiagramTask(const Case& c) : case_(c), grid_(make_grid(c)) {}

CheckpointHeader OrbitDiagramTask::checkpoint_header() const {
  return CheckpointHeader{case_hash(case_, grid_), static_cast<std::int64_t>(grid_.size()), case_.analysis.samples};
}

std::string OrbitDiagramTask::where(std::int64_t index) const {
  char value[32];
  std::snprintf(value, sizeof value, "%.6g", grid_.value(static_cast<std::size_t>(index)));
  return grid_.parameter + " = " + value;
}

std::optional<PointOutcome> OrbitDiagramTask::compute(std::size_t index, const std::vector<double>* seed) const {
  std::optional<PointRecord> r = case_.model.type == ModelType::reduced
                                     ? compute_point<ReducedModel>(case_, grid_, index, seed)
                                     : compute_point<FullModel>(case_, grid_, index, seed);
  if (!r) return std::nullopt;
  return outcome(std::move(*r), checkpoint_header());
}

// The lanes pay for independent points on eccentric orbits: the swept e, unless it stays 0, or
// the case's. On x86-64, where they were measured (lanes.hpp): 2.46× in AVX2 builds, 1.11× as
// two SSE2 halves in the baseline, with bitwise the results of one point at a time there.
bool OrbitDiagramTask::in_lanes() const {
#ifdef __x86_64__
  const auto positive = [](double e) { return e > 0.0; };
  const bool eccentric = grid_.parameter != "orbit.eccentricity" ? case_.orbit.eccentricity > 0.0
                         : grid_.listed.empty()                 ? grid_.from > 0.0 || grid_.to > 0.0
                                                                : std::any_of(grid_.listed.begin(), grid_.listed.end(), positive);
  return case_.model.type == ModelType::reduced && !continuation() && case_.integrator.stepper == "dopri5" && eccentric;
#else
  return false;
#endif
}

std::size_t OrbitDiagramTask::together() const { return in_lanes() ? lane_count : 1; }

std::optional<std::vector<PointOutcome>> OrbitDiagramTask::compute_together(const std::vector<std::size_t>& indices) const {
  if (!in_lanes()) return PointTask::compute_together(indices);
  std::optional<std::vector<PointRecord>> records = compute_lanes(case_, grid_, indices);
  if (!records) return std::nullopt;
  std::vector<PointOutcome> out;
  for (PointRecord& r : *records) out.push_back(outcome(std::move(r), checkpoint_header()));
  return out;
}

PointOutcome OrbitDiagramTask::decode(const char* payload, std::size_t size) const {
  return outcome(decode_payload(payload, size), checkpoint_header());
}

void OrbitDiagramTask::write(ResultFile& out, const std::vector<PointOutcome>& points, const std::string& shard) const {
  std::vector<PointRecord> records;
  for (const PointOutcome& p : points) records.push_back(decode_payload(p.payload.data(), p.payload.size()));
  const KeySpec* key = find_key(grid_.parameter);
  SweepMeta meta;
  meta.parameter = grid_.parameter;
  meta.units = key->unit;
  meta.long_name = key->meaning;
  meta.case_hash = case_hash(case_, grid_);
  meta.points = static_cast<std::int64_t>(grid_.size());
  meta.samples = case_.analysis.samples;
  meta.shard = shard;
  meta.seeding = case_.analysis.seeding;
  meta.continuation_block = case_.analysis.continuation_block;
  meta.transient_orbits = case_.analysis.transient_orbits;
  meta.lyapunov = case_.analysis.lyapunov;
  write_bifurcation(out, meta, records);
}

}  // namespace tether::sweep
