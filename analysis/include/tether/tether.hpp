#pragma once
// tether's public C++ API in one header: the system interface, the integrators, the models
// and their environment kernels (tether::core), and every analysis algorithm
// (tether::analysis, header-only). With CMake:
//     find_package(tether CONFIG REQUIRED)
//     target_link_libraries(app PRIVATE tether::core tether::analysis)
// A user-defined system needs only tether::analysis (it links no library); the models and
// the case table need tether::core.
//
// Not included, because they bring their own dependencies:
//   tether/analysis/result_file.hpp   HDF5 result files (tether::io, needs HDF5)
//   tether/sweep/*.hpp                the batch sweep driver (tether::sweep, OpenMP, MPI)
//   tether/analysis/test_systems.hpp  Lorenz, Rössler, linear and forced oscillators,
//                                     with their published exponents (used by the tests)

// The system interface, the integrators and the build's version.
#include "tether/dopri5_lanes.hpp"
#include "tether/integrator.hpp"
#include "tether/lanes.hpp"
#include "tether/system.hpp"
#include "tether/version.hpp"

// tether::core: constants, case keys, Kepler orbits, environment kernels, the models.
#include "tether/case.hpp"
#include "tether/constants.hpp"
#include "tether/environment/atmosphere.hpp"
#include "tether/environment/gravity.hpp"
#include "tether/environment/heating.hpp"
#include "tether/environment/solar.hpp"
#include "tether/kepler.hpp"
#include "tether/models/full_equilibria.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/models/rigid_dumbbell.hpp"
#include "tether/settings.hpp"
#include "tether/sin_cos.hpp"

// tether::analysis: algorithms over any System; each returns a result with a Status.
#include "tether/analysis/chaos_indicators.hpp"
#include "tether/analysis/equilibria.hpp"
#include "tether/analysis/jacobian.hpp"
#include "tether/analysis/lyapunov.hpp"
#include "tether/analysis/lyapunov_ensemble.hpp"
#include "tether/analysis/orbit_diagram.hpp"
#include "tether/analysis/orbit_diagram_lanes.hpp"
#include "tether/analysis/periodic_orbit.hpp"
#include "tether/analysis/periods.hpp"
#include "tether/analysis/poincare.hpp"
#include "tether/analysis/status.hpp"
#include "tether/analysis/tangent.hpp"
