// `tether simulate`: time series of the observables, streamed to HDF5.
#include <cstdio>
#include <iostream>
#include <optional>
#include <type_traits>
#include <vector>

#include "../sweep/interrupt.hpp"
#include "../sweep/progress.hpp"
#include "commands.hpp"
#include "tether/analysis/periods.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/integrator.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

namespace tether::commands {

namespace {

std::vector<double> index_range(int first, int count) {
  std::vector<double> v(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) v[static_cast<std::size_t>(i)] = first + i;
  return v;
}

// What only the full model has: tensions along the tether, and each perturbation's own
// quantities when it is switched on.
struct FullModelSeries {
  SeriesWriter tension;
  std::optional<SeriesWriter> temperature, density, eclipse;

  static SeriesWriter coordinates_and_tension(ResultFile& out, const FullModel& m) {
    out.write_coordinate("/timeseries/segment", index_range(1, m.segment_count()), "",
                         "segment j, joining node j-1 and node j (node 0 = M, node n+1 = S)");
    out.write_coordinate("/timeseries/node", index_range(0, m.node_count()), "",
                         "node i (0 = M, 1..n = beads, n+1 = S)");
    return out.matrix_series("/timeseries/tension", "N", "Kelvin-Voigt tension of each segment", "/timeseries/time",
                             "/timeseries/segment", static_cast<hsize_t>(m.segment_count()));
  }

  FullModelSeries(ResultFile& out, const FullModel& m) : tension(coordinates_and_tension(out, m)) {
    const auto& env = m.environment();
    if (env.heating)
      temperature.emplace(out.matrix_series("/timeseries/temperature", "K", "segment temperature",
                                            "/timeseries/time", "/timeseries/segment",
                                            static_cast<hsize_t>(m.segment_count())));
    if (env.drag)
      density.emplace(out.matrix_series("/timeseries/density", "kg/m^3", "air density at each node's altitude",
                                        "/timeseries/time", "/timeseries/node",
                                        static_cast<hsize_t>(m.node_count())));
    if (env.heating || env.solar_pressure)
      eclipse.emplace(out.series("/timeseries/eclipse", "", "1 while M is in the Earth's cylindrical shadow, else 0",
                                 "/timeseries/time"));
  }
  void append(const FullModel& m, const State& x) {
    tension.append(m.tensions(x));
    if (temperature) temperature->append(m.temperatures(x));
    if (density) density->append(m.densities(x));
    if (eclipse) eclipse->append(m.mother_in_shadow(x) ? 1.0 : 0.0);
  }
  void flush() {
    tension.flush();
    for (auto* s : {&temperature, &density, &eclipse})
      if (*s) (*s)->flush();
  }
};

template <class Model>
int run(const cli::CommandLine& cl, const Model& model, const std::string& model_name) {
  const Case& c = cl.config;
  ResultFile out(cl.output, cl.force);
  out.write_provenance({cl.text, model_name});
  out.write_parameters(c);

  SeriesWriter time = out.coordinate_series("/timeseries/time", "s", "time since perigee passage at t = 0");
  SeriesWriter pitch = out.series("/timeseries/pitch", "rad", "pitch angle θ of S in the orbital frame", "/timeseries/time");
  SeriesWriter pitch_rate = out.series("/timeseries/pitch_rate", "rad/s", "pitch rate dθ/dt", "/timeseries/time");
  SeriesWriter out_of_plane =
      out.series("/timeseries/out_of_plane", "rad", "out-of-plane angle φ of S", "/timeseries/time");
  SeriesWriter lateral = out.series("/timeseries/lateral", "m", "lateral displacement ρx of S", "/timeseries/time");
  SeriesWriter longitudinal = out.series("/timeseries/longitudinal", "m",
                                         "longitudinal displacement of S: |ρ| minus its equilibrium value",
                                         "/timeseries/time");
  SeriesWriter anomaly = out.series("/timeseries/true_anomaly", "rad", "true anomaly ν of M", "/timeseries/time");
  std::optional<SeriesWriter> state;
  if (c.output.full_state) {
    out.write_coordinate("/timeseries/state_index", index_range(0, static_cast<int>(model.dimension())), "",
                         "index into the state vector (see README: state layout)");
    state.emplace(out.matrix_series("/timeseries/state", "SI", "full state vector", "/timeseries/time",
                                    "/timeseries/state_index", static_cast<hsize_t>(model.dimension())));
  }

  std::optional<FullModelSeries> extras;
  if constexpr (std::is_same_v<Model, FullModel>) extras.emplace(out, model);

  // Kept in memory only for the end-of-run summary; three doubles per sample.
  std::vector<double> ts, lat, lon;
  const State x0 = model.initial_state(c.initial.pitch, c.initial.pitch_rate);
  int status = 0;
  std::string failure;
  sweep::TimeProgress progress(0.0, c.output.duration, cl.quiet, "tether simulate: ");
  WorkCounters work;
  try {
    integrate_observed(model, x0, 0.0, c.output.duration, c.output.interval, integrator_settings(c),
                       [&](double t, const State& x) {
                         time.append(t);
                         pitch.append(model.pitch(x, t));
                         pitch_rate.append(model.pitch_rate(x, t));
                         out_of_plane.append(model.out_of_plane(x, t));
                         const double x_lateral = model.lateral(x, t), x_longitudinal = model.longitudinal(x, t);
                         lateral.append(x_lateral);
                         longitudinal.append(x_longitudinal);
                         anomaly.append(model.true_anomaly(x, t));
                         if (state) state->append(x);
                         if constexpr (std::is_same_v<Model, FullModel>) extras->append(model, x);
                         ts.push_back(t);
                         lat.push_back(x_lateral);
                         lon.push_back(x_longitudinal);
                         progress.update(t);
                         return !sweep::stop_requested();  // only under a StopOnSignal (Python)
                       },
                       &work);
  } catch (const IntegrationError& e) {
    failure = e.what();
    status = 1;
  }
  progress.finish();
  sweep::throw_if_stopped();  // nothing is committed
  for (SeriesWriter* s : {&time, &pitch, &pitch_rate, &out_of_plane, &lateral, &longitudinal, &anomaly}) s->flush();
  if (state) state->flush();
  if (extras) extras->flush();
  out.set_attribute("/", "status", failure.empty() ? std::string("ok") : "failed: " + failure);
  out.write_work_counters("/timeseries", work);
  out.commit();

  const auto lateral_period = mean_period(upward_crossings(ts, lat));
  const auto longitudinal_period = mean_period(upward_crossings(ts, derivative(ts, lon)));
  if (!cl.quiet) {
    std::printf("tether simulate: %s model, %zu samples over %.1f s -> %s\n", model_name.c_str(), ts.size(),
                ts.empty() ? 0.0 : ts.back(), cl.output.c_str());
    if (lateral_period) std::printf("  lateral period (upward zero crossings of x):         %.2f s\n", *lateral_period);
    if (longitudinal_period)
      std::printf("  longitudinal period (upward zero crossings of d|ρ|/dt): %.2f s\n", *longitudinal_period);
    std::printf("  work: %s (%s)\n", to_string(work).c_str(), c.integrator.stepper.c_str());
  }
  if (status) std::fprintf(stderr, "tether simulate: %s (the samples up to then are in %s)\n", failure.c_str(),
                           cl.output.c_str());
  return status;
}

}  // namespace

int simulate(int argc, const char* const* argv) {
  const cli::CommandLine cl = cli::parse(argc, argv);
  if (cl.help) {
    std::cout << "tether simulate [CASE.ini] [--section.key=value ...] [-o FILE.h5] [--force]\n"
                 "  Integrates the case and writes /timeseries/{time, pitch, pitch_rate, out_of_plane, lateral,\n"
                 "  longitudinal, true_anomaly} (and /timeseries/state with output.full_state=true).\n";
    cli::print_keys(std::cout, Case{});
    return 0;
  }
  return with_model(cl, [&](const auto& model, const char* name) { return run(cl, model, name); });
}

}  // namespace tether::commands
