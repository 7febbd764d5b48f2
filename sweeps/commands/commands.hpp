#pragma once
// The `tether` subcommands. Each returns the process exit status.
#include "../cli/command_line.hpp"

namespace tether::commands {

int simulate(int argc, const char* const* argv);
int equilibria(int argc, const char* const* argv);
int bench(int argc, const char* const* argv);
int bifurcation(int argc, const char* const* argv);
int merge(int argc, const char* const* argv);
int poincare(int argc, const char* const* argv);
int lyapunov(int argc, const char* const* argv);
int atmosphere(int argc, const char* const* argv);

}  // namespace tether::commands
