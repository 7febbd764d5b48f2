// The stability report of the reduced two-DOF tether model's downward equilibrium on the
// paper's default case (350 km circular orbit, l = 10 km): Newton from the static state on
// the local vertical, then the eigenvalues of the analytic Jacobian. Each imaginary pair
// ±iω is a mode of period 2π/ω; `tether equilibria --model.type=reduced` prints the same
// (pitch libration 3167.82 s, longitudinal 88.85 s).
//
// usage: equilibrium_report [OUT.h5]     (writes /equilibrium/{state, period} when given)
#include <cmath>
#include <complex>
#include <cstdio>
#include <string>
#include <vector>

#include "tether/analysis/equilibria.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/case.hpp"
#include "tether/constants.hpp"
#include "tether/models/reduced_model.hpp"

int main(int argc, char** argv) {
  tether::Case config;  // every key at its default: the paper's ideal case
  config.model.type = tether::ModelType::reduced;
  const tether::ReducedModel model = tether::ReducedModel::from_case(config);

  tether::analysis::NewtonOptions newton;
  newton.residual_tolerance = 1e-12;  // [m/s²]: the forces balance to round-off
  const tether::analysis::Root root =
      tether::analysis::newton_root(model, model.initial_state(0.0, 0.0), 0.0, newton);
  if (root.status != tether::analysis::Status::ok) {
    std::fprintf(stderr, "equilibrium_report: %s\n", root.message.c_str());
    return 1;
  }
  const tether::analysis::Linearisation lin = tether::analysis::linearise(model, root.state, 0.0);
  std::printf("down equilibrium: x = %+.4f m, y = %+.4f m, %s\n", root.state[0], root.state[2],
              std::string(tether::analysis::to_string(lin.type)).c_str());
  std::vector<double> periods;
  for (Eigen::Index k = 0; k < lin.eigenvalues.size(); ++k) {
    const std::complex<double> l = lin.eigenvalues[k];
    if (l.imag() <= 0.0) continue;  // one line per conjugate pair
    periods.push_back(2.0 * tether::constants::pi / l.imag());
    std::printf("  lambda = %+.5e %+.5ei 1/s   period %.2f s\n", l.real(), l.imag(), periods.back());
  }
  if (argc > 1) {
    tether::ResultFile out(argv[1], /*overwrite=*/true);
    out.write_provenance({"equilibrium_report", "reduced"});
    out.write_parameters(config);
    std::vector<double> index(periods.size());
    for (std::size_t k = 0; k < index.size(); ++k) index[k] = static_cast<double>(k);
    out.write_coordinate("/equilibrium/mode", index, "-", "mode index");
    out.write_vector("/equilibrium/period", periods, "s", "linear period of the mode", "/equilibrium/mode");
    out.commit();
    std::printf("wrote %s\n", argv[1]);
  }
  return 0;
}
