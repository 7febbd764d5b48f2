# tether::headers: the system interface and the integration driver (system.hpp,
# integrator.hpp), header-only; tether::analysis builds on it without linking any tether
# library. tether::core: the models, kernels and case table, compiled.
add_library(tether_headers INTERFACE)
add_library(tether::headers ALIAS tether_headers)
set_target_properties(tether_headers PROPERTIES EXPORT_NAME headers)
target_include_directories(tether_headers INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(tether_headers INTERFACE cxx_std_20)
target_link_libraries(tether_headers INTERFACE Eigen3::Eigen Boost::headers)

add_library(tether_core STATIC
  src/case.cpp
  src/full_equilibria.cpp
  src/full_model.cpp
  src/full_model_forces.cpp
  src/full_model_jacobian.cpp
  src/full_model_solver.cpp
  src/kepler.cpp
  src/reduced_model.cpp
  src/rigid_dumbbell.cpp
  src/sparse_lu.cpp
)
add_library(tether::core ALIAS tether_core)
set_target_properties(tether_core PROPERTIES EXPORT_NAME core)
target_link_libraries(tether_core PUBLIC tether_headers)
# KLU (SuiteSparse) factorises the Rosenbrock method's sparse W (sparse_lu.hpp). Debian's 5.12
# ships no CMake package: found by path; the shared libklu brings AMD, COLAMD and BTF itself.
find_path(KLU_INCLUDE_DIR klu.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(KLU_LIBRARY klu REQUIRED)
target_include_directories(tether_core PRIVATE ${KLU_INCLUDE_DIR})
target_link_libraries(tether_core PRIVATE ${KLU_LIBRARY})
# Eigen's ABI: the library is built for x86-64-v3 where the CPU has it, and Eigen then aligns
# its heap blocks to 32 bytes with its own allocator (EIGEN_MALLOC_ALREADY_ALIGNED = 0). A user's
# code built for the baseline would free those blocks with std::free and align fixed-size
# members to 16: a VectorXd returned by initial_state() would crash when it is destroyed.
# Fixing both bounds at 32 for every side makes them agree. It changes no computed value.
target_compile_definitions(tether_core PUBLIC EIGEN_MAX_ALIGN_BYTES=32 EIGEN_MAX_STATIC_ALIGN_BYTES=32)
configure_file(include/tether/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tether/version.hpp @ONLY)
# Without trapping semantics GCC may turn the full-model's shadow test into a select, and
# so vectorise that loop; the library never reads FP flags or unmasks traps, but that RHS may
# now raise flags spuriously, so the flag is confined to its source files (the headers compute
# the same values either way). No other math flag is relaxed (-fno-math-errno, for all of
# tether's own sources, is in the top-level CMakeLists.txt): IEEE results are unchanged.
set_source_files_properties(src/full_model.cpp src/full_model_forces.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
