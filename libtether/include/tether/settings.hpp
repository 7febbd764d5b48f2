#pragma once
// Translation of a Case's [integrator] section into IntegratorSettings.
#include "tether/case.hpp"
#include "tether/integrator.hpp"

namespace tether {

inline IntegratorSettings integrator_settings(const Case& c) {
  IntegratorSettings s;
  s.rtol = c.integrator.rtol;
  s.atol = c.integrator.atol;
  s.max_step = c.integrator.max_step;
  s.max_steps = c.integrator.max_steps;
  s.stability_limit = c.integrator.stability_limit;
  s.handover = c.integrator.handover;
  s.tangent_tolerance = c.integrator.tangent_tolerance;
  // The words are those case.cpp accepts for integrator.stepper.
  for (const StepperKind k :
       {StepperKind::dopri5, StepperKind::dop853, StepperKind::lsrk134, StepperKind::rkf78, StepperKind::rodas})
    if (c.integrator.stepper == to_string(k)) s.stepper = k;
  return s;
}

}  // namespace tether
