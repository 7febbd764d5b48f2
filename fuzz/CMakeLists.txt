# The libFuzzer harness over case-file and command-line parsing (the `fuzz` preset: clang-14,
# -fsanitize=fuzzer plus ASan and UBSan, set in CMakePresets.json). It compiles the parsing
# sources itself, so the fuzz build needs neither HDF5 nor the sweep driver.
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
add_executable(fuzz_case_parsing
  case_parsing.cpp
  ${PROJECT_SOURCE_DIR}/sweeps/cli/command_line.cpp
  ${PROJECT_SOURCE_DIR}/sweeps/sweep/grid.cpp
)
target_include_directories(fuzz_case_parsing PRIVATE ${PROJECT_SOURCE_DIR}/sweeps)
target_link_libraries(fuzz_case_parsing PRIVATE tether::core Boost::program_options)
target_link_options(fuzz_case_parsing PRIVATE -fsanitize=fuzzer)

# A bounded run: TETHER_FUZZ_RUNS executions from the seeds (the shipped cases and
# fuzz/seeds/), new inputs kept in the build tree's corpus. Any finding fails the test and
# leaves crash-*/timeout-* files in the build directory.
set(TETHER_FUZZ_RUNS 10000 CACHE STRING "executions of the fuzz test (about 50-100 a second on one core)")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/corpus)
add_test(NAME fuzz_case_parsing
         COMMAND fuzz_case_parsing -runs=${TETHER_FUZZ_RUNS} -max_len=4096 -timeout=10 -rss_limit_mb=2048
                 ${CMAKE_CURRENT_BINARY_DIR}/corpus ${PROJECT_SOURCE_DIR}/sweeps/cases ${CMAKE_CURRENT_SOURCE_DIR}/seeds
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(fuzz_case_parsing PROPERTIES LABELS fuzz TIMEOUT 3600)
