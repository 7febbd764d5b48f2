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
  s.stepper = c.integrator.stepper == "rkf78" ? StepperKind::rkf78 : StepperKind::dopri5;
  return s;
}

}  // namespace tether
