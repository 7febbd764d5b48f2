#pragma once
// Test helper: integrates a model and samples its observables at a fixed interval.
#include <vector>

#include "tether/integrator.hpp"

namespace tether::testing {

struct SampledRun {
  std::vector<double> time, pitch, lateral, longitudinal;
  State final_state;
};

template <class Model>
SampledRun sample(const Model& model, const State& x0, double duration, double interval,
                  const IntegratorSettings& settings) {
  SampledRun run;
  run.final_state = integrate_observed(model, x0, 0.0, duration, interval, settings, [&](double t, const State& x) {
    run.time.push_back(t);
    run.pitch.push_back(model.pitch(x, t));
    run.lateral.push_back(model.lateral(x, t));
    run.longitudinal.push_back(model.longitudinal(x, t));
    return true;
  });
  return run;
}

}  // namespace tether::testing
