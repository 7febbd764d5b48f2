#pragma once
// The paper's reduced model (Case defaults: l = 10 km, EA = 5e4 N, m_S = 1000 kg, perigee at
// 350 km) on an orbit of eccentricity e, as the Fig. 14 sweep builds its points.
#include "tether/case.hpp"
#include "tether/models/reduced_model.hpp"

namespace tether::test {

inline ReducedModel paper_model(double e, SpringLaw spring = SpringLaw::two_sided) {
  Case c;
  c.model.type = ModelType::reduced;
  c.model.spring = spring;
  c.orbit.eccentricity = e;
  return ReducedModel::from_case(c);
}

}  // namespace tether::test
