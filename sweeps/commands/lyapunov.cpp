// `tether lyapunov`: Lyapunov exponents by the variational equations with QR
// re-orthonormalisation (the k largest) and, as a cross-check, the largest by two-trajectory
// renormalisation (analysis/lyapunov.hpp), with their convergence histories, in 1/s and per orbit.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "../sweep/progress.hpp"
#include "commands.hpp"
#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

namespace tether::commands {

namespace {

double period_of(const ReducedModel& m) { return m.orbital_period(); }
double period_of(const FullModel& m) { return m.parameters().orbit.period(); }

std::vector<double> to_vector(const Eigen::VectorXd& v, double factor = 1.0) {
  std::vector<double> out(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) out[static_cast<std::size_t>(i)] = factor * v[i];
  return out;
}

std::vector<double> one_based(Eigen::Index count) {
  std::vector<double> v(static_cast<std::size_t>(count));
  for (Eigen::Index i = 0; i < count; ++i) v[static_cast<std::size_t>(i)] = static_cast<double>(i + 1);
  return v;
}

void write_result(ResultFile& out, const std::string& group, const analysis::LyapunovResult& r, double T,
                  const std::string& what) {
  const std::string index = group + "/exponent_index";
  const std::string time = group + "/history_time";
  out.write_coordinate(index, one_based(r.exponents.size()), "", "exponent number j (λ_1 ≥ λ_2 ≥ ...)");
  out.write_vector(group + "/exponents", to_vector(r.exponents), "1/s", what, index);
  out.write_vector(group + "/errors", to_vector(r.errors), "1/s", "batch-means standard error of " + what, index);
  out.write_vector(group + "/exponents_per_orbit", to_vector(r.exponents, T), "1/orbit", what + ", per orbit", index);
  out.write_vector(group + "/errors_per_orbit", to_vector(r.errors, T), "1/orbit",
                   "batch-means standard error, per orbit", index);
  out.write_coordinate(time, to_vector(r.history_time), "s", "averaging time (after the transient)");
  out.write_matrix(group + "/history", r.history, "1/s", "running estimate of " + what, time, index);
  out.write_matrix(group + "/history_per_orbit", r.history * T, "1/orbit", "running estimate, per orbit", time, index);
  out.set_attribute(group, "status", std::string(analysis::to_string(r.status)));
  out.set_attribute(group, "message", r.message);
  out.set_attribute(group, "blocks", static_cast<double>(r.blocks));
  out.write_work_counters(group, r.work);
}

template <class Model>
int run(const cli::CommandLine& cl, const Model& model, const std::string& model_name) {
  const Case& c = cl.config;
  const double T = period_of(model);
  const Eigen::Index n = model.dimension();
  if (c.analysis.exponents > n) {
    throw CaseError("analysis.exponents = " + std::to_string(c.analysis.exponents) + " is outside [0, " +
                    std::to_string(n) + "] (the " + model_name + " model has " + std::to_string(n) + " states)");
  }
  const double total = c.analysis.lyapunov_time > 0.0 ? c.analysis.lyapunov_time : 200.0 * T;
  const double tau = c.analysis.renormalisation_interval > 0.0 ? c.analysis.renormalisation_interval : T / 20.0;
  if (total < tau) {
    throw CaseError("analysis.lyapunov_time = " + std::to_string(total) + " is outside [renormalisation_interval = " +
                    std::to_string(tau) + ", inf)");
  }
  const double transient = c.analysis.transient_orbits * T;
  const long blocks = static_cast<long>(std::floor(total / tau));
  const long stride = std::max(1L, blocks / 1000);  // at most ~1000 history rows
  const IntegratorSettings settings = integrator_settings(c);
  const State x0 = model.initial_state(c.initial.pitch, c.initial.pitch_rate);

  analysis::LyapunovOptions so;
  so.count = c.analysis.exponents;
  so.transient_time = transient;
  so.total_time = total;
  so.renormalisation_interval = tau;
  so.history_stride = stride;
  // The two methods run one after the other, each over [0, transient + total]: one progress
  // line each.
  std::optional<sweep::TimeProgress> progress;
  const auto report = [&progress](double t) { progress->update(t); };
  progress.emplace(0.0, transient + total, cl.quiet, "tether lyapunov (spectrum): ");
  so.progress = report;
  const analysis::LyapunovResult spectrum = analysis::lyapunov_spectrum(model, x0, 0.0, settings, so);
  progress->finish();

  analysis::TwoTrajectoryOptions to;
  to.transient_time = transient;
  to.total_time = total;
  to.renormalisation_interval = tau;
  to.history_stride = stride;
  to.progress = report;
  progress.emplace(0.0, transient + total, cl.quiet, "tether lyapunov (two trajectories): ");
  const analysis::LyapunovResult pair = analysis::largest_lyapunov_two_trajectory(model, x0, 0.0, settings, to);
  progress->finish();

  ResultFile out(cl.output, cl.force);
  out.write_provenance({cl.text, model_name});
  out.write_parameters(c);
  write_result(out, "/lyapunov", spectrum, T, "Lyapunov exponent (variational equations, QR)");
  write_result(out, "/lyapunov/two_trajectory", pair, T, "largest Lyapunov exponent (two trajectories)");
  out.set_attribute("/lyapunov", "orbital_period", T);
  out.set_attribute("/lyapunov", "orbital_period.units", std::string("s"));
  out.set_attribute("/lyapunov", "per_orbit", std::string("value per orbit = value in 1/s times orbital_period"));
  out.set_attribute("/lyapunov", "transient_time", transient);
  out.set_attribute("/lyapunov", "total_time", total);
  out.set_attribute("/lyapunov", "renormalisation_interval", tau);
  out.commit();

  if (!cl.quiet) {
    std::printf("tether lyapunov: %s model (%ld states), e = %g, %.0f orbits after %d transient (T = %.1f s), "
                "renormalisation every %.1f s -> %s\n",
                model_name.c_str(), static_cast<long>(n), c.orbit.eccentricity, total / T, c.analysis.transient_orbits,
                T, tau, cl.output.c_str());
    std::printf("  spectrum, variational equations + QR (%s: %s):\n", std::string(analysis::to_string(spectrum.status)).c_str(),
                spectrum.message.c_str());
    std::printf("     j        λ_j [1/s]      ± error      λ_j [1/orbit]    ± error\n");
    for (Eigen::Index j = 0; j < spectrum.exponents.size(); ++j) {
      std::printf("  %4ld  %+14.6e  %11.3e    %+12.5f  %10.5f\n", static_cast<long>(j + 1), spectrum.exponents[j],
                  spectrum.errors[j], spectrum.exponents[j] * T, spectrum.errors[j] * T);
    }
    if (pair.exponents.size() > 0) {
      std::printf("  largest, two trajectories (%s):\n  %4d  %+14.6e  %11.3e    %+12.5f  %10.5f\n",
                  std::string(analysis::to_string(pair.status)).c_str(), 1, pair.exponents[0], pair.errors[0],
                  pair.exponents[0] * T, pair.errors[0] * T);
    }
    if (spectrum.exponents.size() > 0 && pair.exponents.size() > 0) {
      const double combined = std::hypot(spectrum.errors[0], pair.errors[0]);
      std::printf("  λ_1 difference between the methods: %.2f combined errors (on sticky chaotic orbits the\n"
                  "  batch-means errors are optimistic; compare several starts for a firm error bar)\n",
                  std::abs(spectrum.exponents[0] - pair.exponents[0]) / combined);
    }
    std::printf("  work (%s): spectrum %s; two trajectories %s\n", c.integrator.stepper.c_str(),
                to_string(spectrum.work).c_str(), to_string(pair.work).c_str());
  }
  const bool failed = spectrum.status == analysis::Status::integration_failed ||
                      pair.status == analysis::Status::integration_failed;
  if (failed) std::fprintf(stderr, "tether lyapunov: %s / %s\n", spectrum.message.c_str(), pair.message.c_str());
  return failed ? 1 : 0;
}

}  // namespace

int lyapunov(int argc, const char* const* argv) {
  const cli::CommandLine cl = cli::parse(argc, argv);
  if (cl.help) {
    std::cout << "tether lyapunov [CASE.ini] [--section.key=value ...] [-o FILE.h5] [--force]\n"
                 "  Lyapunov exponents of the trajectory from initial.*, after analysis.transient_orbits orbits,\n"
                 "  averaged over analysis.lyapunov_time (0: 200 orbits) with renormalisation every\n"
                 "  analysis.renormalisation_interval (0: 1/20 orbit). analysis.exponents sets how many (0: all;\n"
                 "  the full model has 132 states, so ask for a few). Writes /lyapunov/{exponents, errors,\n"
                 "  exponents_per_orbit, errors_per_orbit, history_time, history, history_per_orbit} and the same\n"
                 "  under /lyapunov/two_trajectory for the largest exponent by two-trajectory renormalisation.\n";
    cli::print_keys(std::cout, Case{});
    return 0;
  }
  require_dense_stepper<analysis::TangentSystem>(cl.config, "lyapunov");
  return with_model(cl, [&](const auto& model, const char* name) { return run(cl, model, name); });
}

}  // namespace tether::commands
