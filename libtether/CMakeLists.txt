add_library(tether_core STATIC
  src/case.cpp
  src/full_equilibria.cpp
  src/full_model.cpp
  src/full_model_jacobian.cpp
  src/kepler.cpp
  src/reduced_model.cpp
  src/rigid_dumbbell.cpp
)
add_library(tether::core ALIAS tether_core)
target_include_directories(tether_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(tether_core PUBLIC cxx_std_20)
target_link_libraries(tether_core PUBLIC Eigen3::Eigen Boost::headers)
configure_file(include/tether/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tether/version.hpp @ONLY)
target_include_directories(tether_core PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
# The RHS kernels call sqrt/pow on every node; without errno semantics GCC may inline and
# share them. Without trapping semantics it may turn the full-model RHS's shadow test into a
# select, and so vectorise that loop; the library never reads FP flags or unmasks traps, but
# that RHS may now raise flags spuriously, so the flag is confined to its source file (the
# headers compute the same values either way). No other math flag is relaxed: IEEE results
# are unchanged.
target_compile_options(tether_core PUBLIC -fno-math-errno)
set_source_files_properties(src/full_model.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
