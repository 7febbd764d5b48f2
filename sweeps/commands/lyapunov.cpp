// `tether lyapunov`: Lyapunov exponents by the variational equations with QR
// re-orthonormalisation (the k largest) and, as a cross-check, the largest by two-trajectory
// renormalisation (analysis/lyapunov.hpp), with their convergence histories, in 1/s and per orbit;
// with analysis.ensemble = M > 1 also the spectrum from M − 1 more starts around the case's
// (analysis/lyapunov_ensemble.hpp), run on OpenMP threads, and the statistics over all M.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <omp.h>

#include "../sweep/interrupt.hpp"
#include "../sweep/progress.hpp"
#include "commands.hpp"
#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/lyapunov_ensemble.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

namespace tether::commands {

namespace {

const std::vector<cli::ExtraFlag> flags = {
    {"threads", "OpenMP threads for the ensemble's starts (default: OMP_NUM_THREADS or all cores)", true},
};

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

// /lyapunov/ensemble: each start's initial state, estimates and outcome, and the summary over
// the starts, over /lyapunov/exponent_index.
void write_ensemble(ResultFile& out, const std::vector<analysis::LibrationStart>& starts,
                    const std::vector<analysis::LyapunovResult>& runs, const analysis::EnsembleSummary& s,
                    double radius) {
  const std::string group = "/lyapunov/ensemble";
  const std::string start = group + "/start";
  const std::string index = "/lyapunov/exponent_index";
  const auto m = static_cast<Eigen::Index>(runs.size());
  const Eigen::Index k = s.mean.size();
  std::vector<double> pitch, pitch_rate;
  std::vector<int> status;
  std::vector<std::string> message;
  Matrix exponents(m, k), errors(m, k);
  for (Eigen::Index i = 0; i < m; ++i) {
    const auto u = static_cast<std::size_t>(i);
    pitch.push_back(starts[u].pitch);
    pitch_rate.push_back(starts[u].pitch_rate);
    status.push_back(static_cast<int>(runs[u].status));
    message.push_back(runs[u].message);
    exponents.row(i) = runs[u].exponents.transpose();
    errors.row(i) = runs[u].errors.transpose();
  }
  std::vector<double> numbers(static_cast<std::size_t>(m));
  for (Eigen::Index i = 0; i < m; ++i) numbers[static_cast<std::size_t>(i)] = static_cast<double>(i);
  out.write_coordinate(start, numbers, "", "start number (0: the case's initial state)");
  out.write_vector(group + "/initial_pitch", pitch, "rad", "initial pitch θ of the start", start);
  out.write_vector(group + "/initial_pitch_rate", pitch_rate, "rad/s", "initial pitch rate dθ/dt of the start", start);
  out.write_matrix(group + "/exponents", exponents, "1/s", "Lyapunov exponent of the start (variational equations, QR)",
                   start, index);
  out.write_matrix(group + "/errors", errors, "1/s", "batch-means standard error of the start's exponent", start,
                   index);
  out.write_ints(group + "/status", status, "outcome of the start (0 ok, 1 integration_failed, 2 not_converged, 3 invalid_argument)", start);
  out.write_strings(group + "/message", message, "the start's status message", start);
  out.write_vector(group + "/mean", to_vector(s.mean), "1/s", "mean exponent over the starts with status ok", index);
  out.write_vector(group + "/standard_error", to_vector(s.standard_error), "1/s",
                   "standard error of the mean over the starts (standard deviation / sqrt(used))", index);
  out.write_vector(group + "/standard_deviation", to_vector(s.standard_deviation), "1/s",
                   "standard deviation of the exponent over the starts", index);
  out.write_vector(group + "/min", to_vector(s.min), "1/s", "smallest exponent over the starts", index);
  out.write_vector(group + "/max", to_vector(s.max), "1/s", "largest exponent over the starts", index);
  out.set_attribute(group, "starts", static_cast<double>(m));
  out.set_attribute(group, "used", static_cast<double>(s.used));
  out.set_attribute(group, "radius", radius);
  out.set_attribute(group, "radius.units", std::string("rad"));
  out.set_attribute(group, "disk", std::string("uniform in (initial pitch, initial pitch rate / mean motion)"));
  out.set_attribute(group, "generator", std::string("std::mt19937_64"));
  out.set_attribute(group, "seed", static_cast<double>(analysis::ensemble_seed));
}

template <class Model>
int run(const cli::CommandLine& cl, const Model& model, const std::string& model_name, int threads) {
  const Case& c = cl.config;
  const double T = period_of(model);
  const Eigen::Index n = model.dimension();
  if (c.analysis.exponents > n) {
    throw CaseError("analysis.exponents = " + std::to_string(c.analysis.exponents) + " is outside [0, " +
                    std::to_string(n) + "] (the " + model_name + " model has " + std::to_string(n) + " states)");
  }
  const double total = lyapunov_duration(c, T), tau = renormalisation_interval(c, T);
  if (total < tau) {
    throw CaseError("analysis.lyapunov_time = " + format_number(total) + " is outside [renormalisation_interval = " +
                    format_number(tau) + ", inf)");
  }
  const double transient = c.analysis.transient_orbits * T;
  const long blocks = static_cast<long>(std::floor(total / tau));
  const long stride = std::max(1L, blocks / 1000);  // at most ~1000 history rows
  const IntegratorSettings settings = integrator_settings(c);
  // The ensemble's starts (start 0 the case's own): states built serially before any run,
  // since initial_state may refuse one.
  const int count = c.analysis.ensemble;
  const std::vector<analysis::LibrationStart> starts = analysis::ensemble_starts(
      count, {c.initial.pitch, c.initial.pitch_rate}, c.analysis.ensemble_radius, 2.0 * std::numbers::pi / T);
  std::vector<State> states;
  for (const analysis::LibrationStart& s : starts) states.push_back(model.initial_state(s.pitch, s.pitch_rate));
  const State& x0 = states[0];

  analysis::LyapunovOptions so;
  so.count = c.analysis.exponents;
  so.transient_time = transient;
  so.total_time = total;
  so.renormalisation_interval = tau;
  so.history_stride = stride;
  // The two methods run one after the other, each over [0, transient + total]: one progress
  // line each.
  std::optional<sweep::TimeProgress> progress;
  const auto report = [&progress](double t) {
    progress->update(t);
    sweep::throw_if_stopped();  // only under a StopOnSignal (Python)
  };
  progress.emplace(0.0, transient + total, cl.quiet, "tether lyapunov (spectrum): ");
  so.progress = report;
  const analysis::LyapunovResult spectrum = analysis::lyapunov_spectrum(model, x0, 0.0, settings, so);
  progress->finish();

  // The ensemble's other starts, one spectrum each on the threads, each with its own model
  // copy and no progress callback: a start's result depends only on its state, never on the
  // thread count.
  std::vector<analysis::LyapunovResult> runs(starts.size());
  runs[0] = spectrum;
  if (count > 1) {
    // A stop unwinds each start within a step; the exception never leaves its thread.
    analysis::LyapunovOptions quiet_options = so;
    quiet_options.progress = [](double) { sweep::throw_if_stopped(); };
    sweep::Progress done(static_cast<std::size_t>(count - 1), 0, cl.quiet, "tether lyapunov (ensemble): ");
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int m = 1; m < count; ++m) {
      const Model copy = model;
      const auto u = static_cast<std::size_t>(m);
      try {
        runs[u] = analysis::lyapunov_spectrum(copy, states[u], 0.0, settings, quiet_options);
      } catch (const sweep::Interrupted&) {
        continue;
      }
#pragma omp critical(tether_lyapunov_progress)
      {
        done.point_done(runs[u].status == analysis::Status::ok);
        done.unit_done("start " + std::to_string(m) + ": " + std::string(analysis::to_string(runs[u].status)));
      }
    }
    done.finish();
    sweep::throw_if_stopped();
  }
  const analysis::EnsembleSummary summary = analysis::summarise_ensemble(runs);

  analysis::TwoTrajectoryOptions to;
  to.transient_time = transient;
  to.total_time = total;
  to.renormalisation_interval = tau;
  to.history_stride = stride;
  to.absolute_separation = c.analysis.separation;  // 0: relative_separation · ‖x‖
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
  if (count > 1) write_ensemble(out, starts, runs, summary, c.analysis.ensemble_radius);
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
    if (count > 1 && summary.mean.size() > 0) {
      std::printf("  ensemble of %d starts in a disk of radius %g rad in (pitch, pitch rate / n), largest exponent:\n"
                  "  start     pitch [rad]   rate [rad/s]     λ_1 [1/s]      ± error   status\n",
                  count, c.analysis.ensemble_radius);
      for (std::size_t m = 0; m < runs.size(); ++m) {
        std::printf("  %5zu  %+13.6e  %+13.6e  %+13.6e  %10.3e   %s\n", m, starts[m].pitch, starts[m].pitch_rate,
                    runs[m].exponents[0], runs[m].errors[0], std::string(analysis::to_string(runs[m].status)).c_str());
      }
      std::printf("  over %ld starts: mean %+.6e, standard error %.3e, standard deviation %.3e, min %+.6e, max %+.6e "
                  "1/s\n  (per orbit: mean %+.5f, standard error %.5f)\n",
                  summary.used, summary.mean[0], summary.standard_error[0], summary.standard_deviation[0],
                  summary.min[0], summary.max[0], summary.mean[0] * T, summary.standard_error[0] * T);
    }
  }
  const bool start_failed = std::any_of(runs.begin(), runs.end(), [](const analysis::LyapunovResult& r) {
    return r.status == analysis::Status::integration_failed;
  });
  const bool failed = start_failed || pair.status == analysis::Status::integration_failed;
  if (failed) {
    std::fprintf(stderr, "tether lyapunov: %s / %s\n", spectrum.message.c_str(), pair.message.c_str());
    for (std::size_t m = 1; m < runs.size(); ++m) {
      if (runs[m].status == analysis::Status::integration_failed)
        std::fprintf(stderr, "tether lyapunov: start %zu: %s\n", m, runs[m].message.c_str());
    }
  }
  return failed ? 1 : 0;
}

}  // namespace

int lyapunov(int argc, const char* const* argv) {
  const cli::CommandLine cl = cli::parse(argc, argv, flags);
  if (cl.help) {
    std::cout << "tether lyapunov [CASE.ini] [--section.key=value ...] [-o FILE.h5] [--force] [--threads T]\n"
                 "  Lyapunov exponents of the trajectory from initial.*, after analysis.transient_orbits orbits,\n"
                 "  averaged over analysis.lyapunov_time (0: analysis.lyapunov_orbits orbits, default 200) with\n"
                 "  renormalisation every analysis.renormalisation_interval (0: 1/20 orbit). analysis.exponents\n"
                 "  sets how many (0: all; the full model has 132 states, so ask for a few). Writes\n"
                 "  /lyapunov/{exponents, errors, exponents_per_orbit, errors_per_orbit, history_time, history,\n"
                 "  history_per_orbit} and the same under /lyapunov/two_trajectory for the largest exponent by\n"
                 "  two-trajectory renormalisation.\n"
                 "  analysis.ensemble = M > 1 adds M - 1 starts uniform in a disk of radius analysis.ensemble_radius\n"
                 "  in (initial.pitch, initial.pitch_rate / mean motion) and writes /lyapunov/ensemble/{start,\n"
                 "  initial_pitch, initial_pitch_rate, exponents, errors, status, message, mean, standard_error,\n"
                 "  standard_deviation, min, max}; the starts run on OpenMP threads, with the same result for any count.\n\n";
    for (const cli::ExtraFlag& f : flags) std::cout << "  --" << f.name << (f.takes_value ? " ARG" : "") << "  " << f.meaning << "\n";
    cli::print_keys(std::cout, Case{});
    return 0;
  }
  require_dense_stepper<analysis::TangentSystem>(cl.config, "lyapunov");
  const int threads = cli::has_extra(cl, "threads")
                          ? static_cast<int>(cli::integer_option("--threads", cli::extra_value(cl, "threads", ""), 1, 4096))
                          : omp_get_max_threads();
  return with_model(cl, [&](const auto& model, const char* name) { return run(cl, model, name, threads); });
}

}  // namespace tether::commands
