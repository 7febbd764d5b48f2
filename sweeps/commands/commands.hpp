#pragma once
// The `tether` subcommands. Each returns the process exit status.
#include "../cli/command_line.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

namespace tether::commands {

// The event-located analyses (poincare, lyapunov, bifurcation) run on DenseIntegrator:
// integrator.stepper must be one of its dense steppers for the case's model, or the request
// is refused (exit 2) before anything runs or is written, rather than silently replaced.
template <class Model>
void require_dense_stepper_for(const Case& c, const char* command) {
  if (has_dense_output<Model>(integrator_settings(c).stepper)) return;
  throw CaseError("integrator.stepper = " + c.integrator.stepper + " is not allowed for tether " + command +
                  ": expected one of " + dense_stepper_names<Model>() +
                  " (its events are located on the dense output, which " + c.integrator.stepper + " lacks)");
}
inline void require_dense_stepper(const Case& c, const char* command) {
  if (c.model.type == ModelType::reduced) require_dense_stepper_for<ReducedModel>(c, command);
  else require_dense_stepper_for<FullModel>(c, command);
}

// Checks the output path, builds the case's model and returns run(model, model_name): the
// one place where a single-trajectory command chooses between the reduced and full models.
template <class Run>
int with_model(const cli::CommandLine& cl, Run&& run) {
  check_output_path(cl.output, cl.force);
  if (cl.config.model.type == ModelType::reduced) return run(ReducedModel::from_case(cl.config), "reduced");
  return run(FullModel::from_case(cl.config), "full");
}

int simulate(int argc, const char* const* argv);
int equilibria(int argc, const char* const* argv);
int bench(int argc, const char* const* argv);
int bifurcation(int argc, const char* const* argv);
int merge(int argc, const char* const* argv);
int poincare(int argc, const char* const* argv);
int lyapunov(int argc, const char* const* argv);
int atmosphere(int argc, const char* const* argv);

}  // namespace tether::commands
