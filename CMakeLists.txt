cmake_minimum_required(VERSION 3.25)
project(tether VERSION 0.1.0 DESCRIPTION "Nonlinear dynamics of flexible tethered satellite systems" LANGUAGES C CXX)

option(TETHER_BUILD_TESTS "Build the Catch2 test suites" ON)
option(TETHER_WITH_MPI "Build MPI support into the sweep driver" OFF)
# x86-64-v3 (AVX2 and FMA) runs the full model 10-30% faster
# than the x86-64 baseline (results/BENCHMARKS.md). It is a fixed instruction set, not
# -march=native, so every such CPU computes the same bits. Used only if the building CPU
# has it; turn it off for a binary that must also run on older CPUs.
option(TETHER_AVX2 "Compile for x86-64-v3 (AVX2, FMA) when the building CPU supports it" ON)
if(TETHER_AVX2)
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS -march=x86-64-v3)
  check_cxx_source_runs("int main() { return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") ? 0 : 1; }"
                        TETHER_CPU_HAS_AVX2)
  unset(CMAKE_REQUIRED_FLAGS)
  if(TETHER_CPU_HAS_AVX2)
    add_compile_options(-march=x86-64-v3)
  else()
    message(STATUS "tether: this CPU lacks AVX2/FMA; building for the x86-64 baseline")
  endif()
endif()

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
