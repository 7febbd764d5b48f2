#pragma once
// The `tether` subcommands. Each returns the process exit status.
#include <string>
#include <type_traits>

#include "../cli/command_line.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

namespace tether::commands {

// The event-located analyses (poincare, lyapunov, bifurcation) run on DenseIntegrator:
// integrator.stepper must be one of its dense steppers for the system they integrate (the
// case's model, or Integrated<model>, e.g. lyapunov's tangent flow), or the request is refused
// (exit 2) before anything runs or is written, rather than silently replaced.
template <class System>
void require_dense_stepper_for(const Case& c, const char* command) {
  const StepperKind kind = integrator_settings(c).stepper;
  if (has_dense_output<System>(kind)) return;
  const std::string why = kind == StepperKind::rodas
                              ? "rodas needs the Jacobian of the system integrated, which tether " +
                                    std::string(command) + "'s lacks"
                              : "its events are located on the dense output, which " + c.integrator.stepper + " lacks";
  throw CaseError("integrator.stepper = " + c.integrator.stepper + " is not allowed for tether " + command +
                  ": expected one of " + dense_stepper_names<System>() + " (" + why + ")");
}
template <template <class> class Integrated = std::type_identity_t>
void require_dense_stepper(const Case& c, const char* command) {
  if (c.model.type == ModelType::reduced) require_dense_stepper_for<Integrated<ReducedModel>>(c, command);
  else require_dense_stepper_for<Integrated<FullModel>>(c, command);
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
