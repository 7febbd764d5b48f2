// The Lyapunov spectrum of a system defined here, not in tether: the Lorenz (1963) flow
//     x' = σ(y − x),  y' = x(ρ − z) − y,  z' = xy − βz,   (σ, ρ, β) = (10, 28, 8/3).
// Published spectrum (0.9056, 0, −14.5723) [Sprott, Chaos and Time-Series Analysis, 2003,
// table A.1]. The system has no jacobian(), so the tangent flow uses tether's finite
// difference; its exponents sum to the divergence −(σ + 1 + β) = −13.6667.
//
// usage: lorenz_lyapunov [AVERAGING_TIME]      (default 2000 time units)
#include <cstdio>
#include <cstdlib>

#include "tether/analysis/lyapunov.hpp"

namespace {

// Any type with dimension() and the Odeint call operator is a tether::System (system.hpp).
struct Lorenz {
  double sigma = 10.0, rho = 28.0, beta = 8.0 / 3.0;
  Eigen::Index dimension() const { return 3; }
  void operator()(const tether::State& x, tether::State& dxdt, double /*t*/) const {
    dxdt[0] = sigma * (x[1] - x[0]);
    dxdt[1] = x[0] * (rho - x[2]) - x[1];
    dxdt[2] = x[0] * x[1] - beta * x[2];
  }
};
static_assert(tether::System<Lorenz>);

}  // namespace

int main(int argc, char** argv) {
  tether::IntegratorSettings settings;
  settings.rtol = settings.atol = 1e-9;
  tether::analysis::LyapunovOptions options;
  options.transient_time = 100.0;  // onto the attractor
  options.total_time = argc > 1 ? std::atof(argv[1]) : 2000.0;
  options.renormalisation_interval = 0.5;
  const tether::State x0 = (tether::State(3) << 1.0, 1.0, 20.0).finished();

  const tether::analysis::LyapunovResult r = tether::analysis::lyapunov_spectrum(Lorenz{}, x0, 0.0, settings, options);
  if (r.status != tether::analysis::Status::ok) {
    std::fprintf(stderr, "lorenz_lyapunov: %s\n", r.message.c_str());
    return 1;
  }
  for (Eigen::Index j = 0; j < r.exponents.size(); ++j) {
    std::printf("lambda%ld = %+.4f +- %.4f\n", static_cast<long>(j + 1), r.exponents[j], r.errors[j]);
  }
  std::printf("sum = %+.4f (divergence %+.4f)\n", r.exponents.sum(), -(10.0 + 1.0 + 8.0 / 3.0));
  return 0;
}
