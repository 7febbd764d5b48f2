// `tether map`: chaos indicators over a 2-D grid of two case keys (sweep/map_task.hpp), on
// the sweep driver (sweep/driver.hpp) as `tether bifurcation` runs.
#include <iostream>

#include "../sweep/map_task.hpp"
#include "commands.hpp"
#include "tether/analysis/tangent.hpp"

namespace tether::commands {

namespace {

std::vector<cli::ExtraFlag> map_flags() {
  std::vector<cli::ExtraFlag> f = {
      {"map.x", "KEY:FROM:TO:N: the x axis, N points of the real case key KEY from FROM to TO (both included)", true},
      {"map.y", "KEY:FROM:TO:M: the y axis, likewise", true},
  };
  for (cli::ExtraFlag& s : sweep_flags("map")) f.push_back(std::move(s));
  return f;
}

}  // namespace

int map(int argc, const char* const* argv, const sweep::PointCallback& on_point) {
  const std::vector<cli::ExtraFlag> flags = map_flags();
  const cli::CommandLine cl = cli::parse(argc, argv, flags);
  if (cl.help) {
    std::cout
        << "tether map --map.x=KEY:FROM:TO:N --map.y=KEY:FROM:TO:M [CASE.ini] [--section.key=value ...]\n"
           "           [-o FILE.h5] [--force] [--quiet] [--resume] [--shard K/N] [--threads T]\n"
           "  Chaos-indicator map: for each of the N x M points (both keys set in the case) integrates the\n"
           "  case from initial.pitch and initial.pitch_rate, discards analysis.transient_orbits orbits,\n"
           "  then runs the tangent flow for analysis.lyapunov_time (0: analysis.lyapunov_orbits orbits,\n"
           "  default 200), renormalised every analysis.renormalisation_interval (0: 1/20 orbit), and\n"
           "  records MEGNO <Y>, SALI, the finite-time largest Lyapunov exponent, whether the tether\n"
           "  tumbled (|pitch| passed pi), max |pitch| and the fraction of time a segment was slack.\n"
           "  analysis.seeding must be fixed: a point's indicators never depend on its neighbours.\n"
           "  Writes /map/{<x key>, <y key>, megno, sali, lyapunov, tumbled, max_pitch, slack_fraction,\n"
           "  status, message, ...} over (y, x). Threads, MPI ranks, --shard K/N (default file\n"
           "  map-K-of-N.h5; join with tether merge), checkpoints and --resume as tether bifurcation.\n\n";
    for (const cli::ExtraFlag& f : flags) std::cout << "  --" << f.name << (f.takes_value ? " ARG" : "") << "  " << f.meaning << "\n";
    cli::print_keys(std::cout, Case{});
    return 0;
  }
  for (const char* axis : {"map.x", "map.y"})
    if (!cli::has_extra(cl, axis))
      throw cli::UsageError(std::string("--") + axis + "=KEY:FROM:TO:N is required (tether map --help)");
  const sweep::Grid x = sweep::parse_map_axis("--map.x", cli::extra_value(cl, "map.x", ""), cl.config);
  const sweep::Grid y = sweep::parse_map_axis("--map.y", cli::extra_value(cl, "map.y", ""), cl.config);
  require_dense_stepper<analysis::TangentSystem>(cl.config, "map");
  if (cl.config.analysis.seeding != "fixed")  // a point's indicators must not depend on its neighbours'
    throw CaseError("analysis.seeding = " + cl.config.analysis.seeding +
                    " is not allowed for tether map: expected fixed (every point starts from initial.*)");
  const sweep::MapTask task(cl.config, x, y);
  return run_sweep_command(cl, argc, argv, task, on_point);
}

}  // namespace tether::commands
