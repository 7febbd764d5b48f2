#pragma once
// The point task of `tether bifurcation`: an orbit diagram over a grid of one case key.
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
//           final state, over analysis.lyapunov_time (0: analysis.lyapunov_orbits orbits,
//           default 200), renormalised every analysis.renormalisation_interval (0: 1/20 orbit).
// Failures (IntegrationError, re-entry, too few passages) are recorded in the point's
// status and message; the sweep goes on. The record is PointRecord (checkpoint.hpp), the
// file's group /bifurcation (bifurcation_file.hpp).
#include "grid.hpp"
#include "point_task.hpp"
#include "tether/case.hpp"

namespace tether::sweep {

class OrbitDiagramTask : public PointTask {
 public:
  explicit OrbitDiagramTask(const Case& c);  // builds the grid: CaseError for bad values
  std::string command() const override { return "bifurcation"; }
  std::size_t size() const override { return grid_.size(); }
  Units units() const override { return work_units(case_, grid_.size()); }
  // With fixed seeding and dopri5, the reduced model's points are integrated four at a time,
  // in lanes (compute_lanes in orbit_diagram_task.cpp).
  std::size_t together() const override;
  bool continuation() const override { return case_.analysis.seeding == "continuation"; }
  CheckpointHeader checkpoint_header() const override;
  std::string where(std::int64_t index) const override;
  std::string grid_text() const override { return grid_.parameter; }
  std::string group() const override { return "/bifurcation"; }
  std::optional<PointOutcome> compute(std::size_t index, const std::vector<double>* seed) const override;
  std::optional<std::vector<PointOutcome>> compute_together(const std::vector<std::size_t>& indices) const override;
  PointOutcome decode(const char* payload, std::size_t size) const override;
  void write(ResultFile& out, const std::vector<PointOutcome>& points, const std::string& shard) const override;

 private:
  bool in_lanes() const;  // reduced model, fixed seeding, dopri5
  Case case_;
  Grid grid_;
};

}  // namespace tether::sweep
