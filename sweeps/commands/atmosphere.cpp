// `tether atmosphere`: the density model against altitude (the paper's Fig. 10), written to
// /atmosphere/{altitude, density} from the same kernel the drag force uses.
#include <cstdio>
#include <iostream>
#include <vector>

#include "commands.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/environment/atmosphere.hpp"

namespace tether::commands {

int atmosphere(int argc, const char* const* argv) {
  const cli::CommandLine cl = cli::parse(argc, argv);
  if (cl.help) {
    std::cout << "tether atmosphere [-o FILE.h5] [--force]\n"
                 "  Writes the linear scale-height density model over 200-600 km (1 km steps):\n"
                 "  /atmosphere/altitude [m] and /atmosphere/density [kg/m^3].\n";
    return 0;
  }
  check_output_path(cl.output, cl.force);
  const environment::AtmosphereModel model;
  std::vector<double> altitude, density;
  for (int km = 200; km <= 600; ++km) {
    altitude.push_back(km * 1e3);
    density.push_back(model.density(km * 1e3));
  }
  ResultFile out(cl.output, cl.force);
  out.write_provenance({cl.text, "atmosphere"});
  out.write_parameters(cl.config);
  out.write_coordinate("/atmosphere/altitude", altitude, "m", "geometric altitude above R_E");
  out.write_vector("/atmosphere/density", density, "kg/m^3", "air density, linear scale-height model",
                   "/atmosphere/altitude");
  out.commit();
  if (!cl.quiet)
    std::printf("tether atmosphere: density %.3g kg/m^3 at 200 km, %.3g at 350 km, %.3g at 600 km -> %s\n",
                density.front(), density[150], density.back(), cl.output.c_str());
  return 0;
}

}  // namespace tether::commands
