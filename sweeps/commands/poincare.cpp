// `tether poincare`: the perigee Poincaré section Σ = {ν ≡ 0 mod 2π} (physics.md §2) of one
// trajectory, written to HDF5 as /poincare/{time, pitch, pitch_rate, true_anomaly, state}
// over the crossing index.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <vector>

#include "../sweep/interrupt.hpp"
#include "../sweep/progress.hpp"
#include "commands.hpp"
#include "tether/analysis/poincare.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

namespace tether::commands {

namespace {

double period_of(const ReducedModel& m) { return m.orbital_period(); }
double period_of(const FullModel& m) { return m.parameters().orbit.period(); }

std::vector<double> index_range(Eigen::Index count) {
  std::vector<double> v(static_cast<std::size_t>(count));
  for (Eigen::Index i = 0; i < count; ++i) v[static_cast<std::size_t>(i)] = static_cast<double>(i);
  return v;
}

template <class Model>
int run(const cli::CommandLine& cl, const Model& model, const std::string& model_name) {
  const Case& c = cl.config;
  const double T = period_of(model);
  analysis::PoincareOptions options;
  options.transient_crossings = c.analysis.transient_orbits;
  options.max_crossings = c.analysis.samples;
  // A generous end time, so that a section that is never crossed cannot run forever.
  options.t_max = 2.0 * T * (c.analysis.transient_orbits + c.analysis.samples + 1);
  // Progress against the expected end, one orbit per passage (t_max is only a safety net).
  sweep::TimeProgress progress(0.0, T * (c.analysis.transient_orbits + c.analysis.samples), cl.quiet,
                               "tether poincare: ");
  options.progress = [&progress](double t) {
    progress.update(t);
    sweep::throw_if_stopped();  // only under a StopOnSignal (Python)
  };
  const State x0 = model.initial_state(c.initial.pitch, c.initial.pitch_rate);
  const analysis::PoincareResult r = analysis::poincare_section(model, x0, 0.0, integrator_settings(c), options);
  progress.finish();

  const std::size_t n = r.times.size();
  std::vector<double> pitch(n), rate(n), anomaly(n);
  Matrix states(static_cast<Eigen::Index>(n), model.dimension());
  for (std::size_t i = 0; i < n; ++i) {
    pitch[i] = model.pitch(r.states[i], r.times[i]);
    rate[i] = model.pitch_rate(r.states[i], r.times[i]);
    anomaly[i] = model.true_anomaly(r.states[i], r.times[i]);
    states.row(static_cast<Eigen::Index>(i)) = r.states[i].transpose();
  }

  ResultFile out(cl.output, cl.force);
  out.write_provenance({cl.text, model_name});
  out.write_parameters(c);
  out.write_coordinate("/poincare/crossing", index_range(static_cast<Eigen::Index>(n)), "",
                       "index of the recorded perigee passage (after the transient ones)");
  out.write_vector("/poincare/time", r.times, "s", "time of the perigee passage", "/poincare/crossing");
  out.write_vector("/poincare/pitch", pitch, "rad", "pitch angle θ of S at perigee passage", "/poincare/crossing");
  out.write_vector("/poincare/pitch_rate", rate, "rad/s", "pitch rate dθ/dt at perigee passage", "/poincare/crossing");
  out.write_vector("/poincare/true_anomaly", anomaly, "rad", "true anomaly ν of M at the passage (≡ 0 mod 2π)",
                   "/poincare/crossing");
  out.write_coordinate("/poincare/state_index", index_range(model.dimension()), "",
                       "index into the state vector (see the model header: state layout)");
  out.write_matrix("/poincare/state", states, "SI", "full state vector at perigee passage", "/poincare/crossing",
                   "/poincare/state_index");
  out.set_attribute("/poincare", "section", std::string("perigee passage: upward zero crossings of sin(nu)"));
  out.set_attribute("/poincare", "transient_crossings", static_cast<double>(c.analysis.transient_orbits));
  out.set_attribute("/poincare", "orbital_period", T);
  out.set_attribute("/poincare", "orbital_period.units", std::string("s"));
  out.set_attribute("/poincare", "status", std::string(analysis::to_string(r.status)));
  out.set_attribute("/poincare", "message", r.message);
  out.write_work_counters("/poincare", r.work);
  out.commit();

  if (!cl.quiet) {
    std::printf("tether poincare: %s model, e = %g, %zu perigee passages after %d transient ones -> %s\n",
                model_name.c_str(), c.orbit.eccentricity, n, c.analysis.transient_orbits, cl.output.c_str());
    if (n > 0) {
      const auto [pmin, pmax] = std::minmax_element(pitch.begin(), pitch.end());
      const auto [rmin, rmax] = std::minmax_element(rate.begin(), rate.end());
      std::printf("  pitch θ      in [%+.6f, %+.6f] rad\n  pitch rate   in [%+.6e, %+.6e] rad/s\n", *pmin, *pmax,
                  *rmin, *rmax);
      std::printf("  first passage at t = %.1f s, last at t = %.1f s (%.2f orbits of %.1f s)\n", r.times.front(),
                  r.times.back(), r.times.back() / T, T);
    }
    std::printf("  work: %s (%s)\n", to_string(r.work).c_str(), c.integrator.stepper.c_str());
  }
  if (r.status != analysis::Status::ok || static_cast<int>(n) < c.analysis.samples) {
    std::fprintf(stderr, "tether poincare: %s (%zu of %d passages recorded in %s)\n", r.message.c_str(), n,
                 c.analysis.samples, cl.output.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int poincare(int argc, const char* const* argv) {
  const cli::CommandLine cl = cli::parse(argc, argv);
  if (cl.help) {
    std::cout << "tether poincare [CASE.ini] [--section.key=value ...] [-o FILE.h5] [--force]\n"
                 "  Perigee Poincaré section of the trajectory from initial.*: discards analysis.transient_orbits\n"
                 "  passages, records analysis.samples, and writes /poincare/{time, pitch, pitch_rate,\n"
                 "  true_anomaly, state} over /poincare/crossing. Works for model.type = reduced and full.\n";
    cli::print_keys(std::cout, Case{});
    return 0;
  }
  require_dense_stepper(cl.config, "poincare");
  return with_model(cl, [&](const auto& model, const char* name) { return run(cl, model, name); });
}

}  // namespace tether::commands
