cmake_minimum_required(VERSION 3.25)
project(tether VERSION 0.1.0 DESCRIPTION "Nonlinear dynamics of flexible tethered satellite systems" LANGUAGES C CXX)

option(TETHER_BUILD_TESTS "Build the Catch2 test suites" ON)
option(TETHER_WITH_MPI "Build MPI support into the sweep driver" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(HDF5 REQUIRED COMPONENTS C CXX HL)
find_package(OpenMP REQUIRED COMPONENTS CXX)
if(TETHER_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()

# Provenance: the commit is baked in at configure time.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE TETHER_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT TETHER_GIT_COMMIT)
  set(TETHER_GIT_COMMIT "unknown")
endif()

add_subdirectory(libtether)
add_subdirectory(analysis)
add_subdirectory(sweeps)

if(TETHER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
