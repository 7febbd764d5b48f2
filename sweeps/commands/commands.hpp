#pragma once
// The `tether` subcommands. Each returns the process exit status.
#include "../cli/command_line.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"

namespace tether::commands {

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
