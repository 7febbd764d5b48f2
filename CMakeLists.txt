cmake_minimum_required(VERSION 3.25)
project(tether VERSION 0.1.0 DESCRIPTION "Nonlinear dynamics of flexible tethered satellite systems" LANGUAGES C CXX)

# As a subproject (add_subdirectory, FetchContent) tether builds only its libraries, and
# only what the found dependencies allow: tether::analysis needs Eigen and Boost headers,
# tether::io adds HDF5, the `tether` program and tether::sweep add Boost.Program_options
# and OpenMP. The tests and the program are for tether's own development and packaging.
option(TETHER_BUILD_TESTS "Build the Catch2 test suites" ${PROJECT_IS_TOP_LEVEL})
option(TETHER_BUILD_PROGRAM "Build the tether command line and tether::sweep (needs HDF5, OpenMP, Boost.Program_options)"
       ${PROJECT_IS_TOP_LEVEL})
option(TETHER_WITH_HDF5 "Build tether::io, the HDF5 result files" ${PROJECT_IS_TOP_LEVEL})
option(TETHER_WITH_MPI "Build MPI support into the sweep driver" OFF)
option(TETHER_BUILD_PYTHON "Build the Python module (python/; needs pybind11, skipped with a message if missing)"
       ${PROJECT_IS_TOP_LEVEL})
option(TETHER_FUZZ "Build the libFuzzer harness (the fuzz preset, clang)" OFF)
option(TETHER_INSTALL "Generate the install rules (cmake --install) and the tether CMake package" ${PROJECT_IS_TOP_LEVEL})
if(TETHER_BUILD_PROGRAM)
  set(TETHER_WITH_HDF5 ON)
endif()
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
    # Directory-scoped: tether's own targets only; it is in no target's usage requirements.
    add_compile_options(-march=x86-64-v3)
  else()
    message(STATUS "tether: this CPU lacks AVX2/FMA; building for the x86-64 baseline")
  endif()
endif()

# The RHS kernels call sqrt/pow on every node; without errno semantics GCC may inline and
# share them. It changes no IEEE result, only whether errno is set. Directory-scoped like
# -march: tether's own sources (libraries, program, tests) get it, a user's targets do not
# (a library must not change its users' math semantics).
add_compile_options(-fno-math-errno)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(TETHER_BUILD_PROGRAM)
  find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
  find_package(OpenMP REQUIRED COMPONENTS CXX)
else()
  find_package(Boost 1.74 REQUIRED)
endif()
if(TETHER_WITH_HDF5)
  find_package(HDF5 REQUIRED COMPONENTS C CXX HL)
endif()
if(TETHER_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()

# The Python module links the same static libraries as the `tether` program, so that both run
# the same machine code (python/tests compares their HDF5 output bit for bit). A module is a
# shared object, so those libraries are compiled position-independent, with
# -fno-semantic-interposition so that calls inside them stay direct and inlinable as in PIE.
# Measured (callgrind, Fig. 4 run): the same bits, +1.3% instructions (+1.7% in the full
# model's RHS, its global data reached through the GOT); -DTETHER_BUILD_PYTHON=OFF avoids it.
if(TETHER_BUILD_PYTHON AND TETHER_BUILD_PROGRAM)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)  # the Debian interpreter, whose pybind11 and numpy we use
  endif()
  find_package(Python 3 COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(pybind11_FOUND)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    add_compile_options(-fno-semantic-interposition)
  else()
    message(STATUS "tether: pybind11 (or the Python headers) not found: the Python module is skipped "
                   "(Debian: apt-get install pybind11-dev python3-pybind11; scripts/setup installs them)")
    set(TETHER_BUILD_PYTHON OFF)
  endif()
elseif(TETHER_BUILD_PYTHON)
  set(TETHER_BUILD_PYTHON OFF)  # it runs the subcommands, which come with the program
endif()

include(GNUInstallDirs)

# Provenance: the commit is baked in at configure time (version.hpp: `tether --version`, the
# HDF5 root attribute git_commit). A commit or checkout moves HEAD's reflog, which re-runs the
# configure step on the next build, so the commit stays that of the sources built.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE TETHER_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT TETHER_GIT_COMMIT)
  set(TETHER_GIT_COMMIT "unknown")
endif()
execute_process(COMMAND git rev-parse --absolute-git-dir WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE tether_git_dir OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(tether_git_dir AND EXISTS "${tether_git_dir}/logs/HEAD")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${tether_git_dir}/logs/HEAD")
endif()

add_subdirectory(libtether)
add_subdirectory(analysis)
if(TETHER_BUILD_PROGRAM)
  add_subdirectory(sweeps)
endif()

if(TETHER_BUILD_TESTS)
  if(NOT TETHER_BUILD_PROGRAM)
    message(FATAL_ERROR "TETHER_BUILD_TESTS needs TETHER_BUILD_PROGRAM (the tests run the tether command line)")
  endif()
  enable_testing()
  add_subdirectory(tests)
endif()

if(TETHER_BUILD_PYTHON)
  add_subdirectory(python)  # after tests/: it registers the pytest suite with ctest
endif()

if(TETHER_FUZZ)
  enable_testing()
  add_subdirectory(fuzz)
endif()

if(TETHER_INSTALL)
  include(cmake/install-rules.cmake)
endif()
