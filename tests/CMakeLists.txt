find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(tether_catch_main OBJECT catch_main.cpp)
target_link_libraries(tether_catch_main PUBLIC Catch2::Catch2)

# tether_test_suite(NAME src...): one Catch2 executable; tests tagged [slow] get the ctest
# label "slow" and are left out of the default run (ctest -LE slow).
#
# The suites in TETHER_ASAN_SUITES also get the label "asan": the sanitizer subset that
# .ci/run builds and runs under the asan preset (ctest --preset asan). They hold the failure
# paths of the command line (bad input, full disks, signals, the sweep's checkpoints), where
# a sanitizer report is likeliest; ctest --preset asan-full runs every default test instead.
set(TETHER_ASAN_SUITES test_cli test_sweeps)
function(tether_test_suite name)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:tether_catch_main>)
  target_link_libraries(${name} PRIVATE tether::io Catch2::Catch2)
  # Suites that run the real command line find it here (support/tether_command.hpp).
  target_compile_definitions(${name} PRIVATE TETHER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             TETHER_EXECUTABLE="$<TARGET_FILE:tether>")
  add_dependencies(${name} tether)
  catch_discover_tests(${name} TEST_SPEC "~[slow]" TEST_LIST ${name}_default_tests PROPERTIES LABELS fast)
  catch_discover_tests(${name} TEST_SPEC "[slow]" PROPERTIES LABELS slow)
  if(name IN_LIST TETHER_ASAN_SUITES)
    # Run by ctest after the discovered tests are defined (one label list, which PROPERTIES
    # of catch_discover_tests cannot pass).
    set(label_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_asan_label.cmake)
    file(WRITE ${label_file} "foreach(t IN LISTS ${name}_default_tests)\n"
                             "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"fast;asan\")\n"
                             "endforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${label_file})
  endif()
endfunction()

add_subdirectory(core)
add_subdirectory(environment)
add_subdirectory(analysis)
add_subdirectory(cli)
add_subdirectory(equilibria)
add_subdirectory(dynamics)
add_subdirectory(sweeps)
add_subdirectory(paper)
if(TETHER_INSTALL)
  add_subdirectory(install)
endif()
