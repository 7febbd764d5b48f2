// The `tether` command line: git-style subcommands (architecture.md).
// Exit status: 0 success, 1 a run that failed (integration), 2 bad input.
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include "cli/command_line.hpp"
#include "commands/commands.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/version.hpp"

namespace {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(int, const char* const*);
};

const Command commands[] = {
    {"simulate", "time series of the observables", tether::commands::simulate},
    {"equilibria", "equilibria, Jacobian eigenvalues and stability report", tether::commands::equilibria},
    {"atmosphere", "air density against altitude (Fig. 10)", tether::commands::atmosphere},
    {"bifurcation", "orbit diagram over a parameter grid (threads, MPI, shards, resume)", tether::commands::bifurcation},
    {"merge", "joins the shard files of a bifurcation sweep", tether::commands::merge},
    {"poincare", "perigee Poincaré section of one trajectory", tether::commands::poincare},
    {"lyapunov", "Lyapunov exponents (spectrum and two-trajectory) with convergence history", tether::commands::lyapunov},
    {"bench", "measures performance (ns per RHS call, Fig. 4 wall time)", tether::commands::bench},
};

void usage(std::ostream& out) {
  out << "tether: nonlinear dynamics of flexible tethered satellite systems\n\n"
         "usage: tether <command> [CASE.ini] [--section.key=value ...] [-o FILE.h5] [--force] [--quiet]\n\n"
         "commands:\n";
  for (const Command& c : commands) out << "  " << c.name << std::string(14 - std::strlen(c.name), ' ') << c.summary << "\n";
  out << "\n'tether <command> --help' describes a command. Case keys (INI sections or --section.key=value):\n";
  tether::cli::print_keys(out, tether::Case{});
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    usage(std::cout);
    return argc < 2 ? 2 : 0;
  }
  if (std::string(argv[1]) == "--version") {
    std::printf("tether %s (git commit %s)\n", tether::version, tether::git_commit);
    return 0;
  }
  for (const Command& c : commands) {
    if (c.name != std::string(argv[1])) continue;
    try {
      return c.run(argc, argv);
    } catch (const tether::CaseError& e) {
      std::fprintf(stderr, "tether %s: error: %s\n", argv[1], e.what());
      return 2;
    } catch (const tether::cli::UsageError& e) {
      std::fprintf(stderr, "tether %s: error: %s\n", argv[1], e.what());
      return 2;
    } catch (const tether::OutputError& e) {
      std::fprintf(stderr, "tether %s: error: %s\n", argv[1], e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "tether %s: error: %s\n", argv[1], e.what());
      return 1;
    }
  }
  std::fprintf(stderr, "tether: error: unknown command '%s' (tether --help lists the commands)\n", argv[1]);
  return 2;
}
