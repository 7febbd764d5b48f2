#pragma once
// What an integration cost, counted as it runs (issue 14 item 5): the measure of work that
// does not depend on the machine, so that a stepper or a tolerance can be compared by the
// counts alone, and a CPU time put beside them.
//
//   rhs_calls             evaluations of the system's f(x, t), over every trial step, the
//                         first derivative and (RODAS) the forward difference for ∂f/∂t
//   accepted_steps        steps that passed the error test
//   rejected_steps        trial steps that failed it (a trial cut to integrator.max_step
//                         before any stage is computed is not counted: it cost nothing)
//   jacobian_evaluations  linearisations at a step's start, system.jacobian(x, t) or the
//                         system's own (HasShiftedSolver) (RODAS: one per accepted step, kept
//                         across its rejections; a fallback from the one to the other within
//                         the step is not counted again); 0 for the explicit methods
//   factorisations        factorisations of I/(γh) − J (RODAS: one per trial step); 0 for
//                         the explicit methods
//
// The counts are exact and integral; they are kept in 64 bits (a long sweep passes 2^31
// RHS calls) and written to HDF5 as 64-bit integers with unit "1".
#include <cstdint>
#include <string>

namespace tether {

struct WorkCounters {
  std::int64_t rhs_calls = 0;
  std::int64_t accepted_steps = 0;
  std::int64_t rejected_steps = 0;
  std::int64_t jacobian_evaluations = 0;
  std::int64_t factorisations = 0;

  WorkCounters& operator+=(const WorkCounters& o) {
    rhs_calls += o.rhs_calls;
    accepted_steps += o.accepted_steps;
    rejected_steps += o.rejected_steps;
    jacobian_evaluations += o.jacobian_evaluations;
    factorisations += o.factorisations;
    return *this;
  }
  friend WorkCounters operator+(WorkCounters a, const WorkCounters& b) { return a += b; }
  friend bool operator==(const WorkCounters&, const WorkCounters&) = default;
};

// For summary lines: "437635 RHS calls, 72939 steps (12 rejected)", and for RODAS
// ", 72939 Jacobians, 72951 factorisations". scripts/bench reads "<N> RHS calls".
inline std::string to_string(const WorkCounters& w) {
  std::string s = std::to_string(w.rhs_calls) + " RHS calls, " + std::to_string(w.accepted_steps) + " steps (" +
                  std::to_string(w.rejected_steps) + " rejected)";
  if (w.jacobian_evaluations > 0 || w.factorisations > 0)
    s += ", " + std::to_string(w.jacobian_evaluations) + " Jacobians, " + std::to_string(w.factorisations) +
         " factorisations";
  return s;
}

}  // namespace tether
