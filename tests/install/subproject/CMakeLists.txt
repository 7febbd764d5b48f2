# tether as a subproject (add_subdirectory) of a header-only user: only tether::analysis is
# used, and the configure step must not need HDF5, OpenMP or Boost.Program_options
# (subproject.cmake disables the first two; the third is never looked for).
cmake_minimum_required(VERSION 3.25)
project(tether_subproject LANGUAGES CXX)
add_subdirectory(${TETHER_SOURCE_DIR} tether)
foreach(target tether_io tether_sweep tether)
  if(TARGET ${target})
    message(FATAL_ERROR "${target} is built although tether is a subproject")
  endif()
endforeach()
if(TETHER_BUILD_TESTS OR TETHER_INSTALL)
  message(FATAL_ERROR "tests or install rules are on although tether is a subproject")
endif()
add_executable(lorenz_lyapunov ${TETHER_SOURCE_DIR}/examples/lorenz_lyapunov.cpp)
target_link_libraries(lorenz_lyapunov PRIVATE tether::analysis)
