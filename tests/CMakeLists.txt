find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(tether_catch_main OBJECT catch_main.cpp)
target_link_libraries(tether_catch_main PUBLIC Catch2::Catch2)

# tether_test_suite(NAME src...): one Catch2 executable; tests tagged [slow] get the ctest
# label "slow" and are left out of the default run (ctest -LE slow).
function(tether_test_suite name)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:tether_catch_main>)
  target_link_libraries(${name} PRIVATE tether::io Catch2::Catch2)
  # Suites that run the real command line find it here (support/tether_command.hpp).
  target_compile_definitions(${name} PRIVATE TETHER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             TETHER_EXECUTABLE="$<TARGET_FILE:tether>")
  add_dependencies(${name} tether)
  catch_discover_tests(${name} TEST_SPEC "~[slow]" PROPERTIES LABELS fast)
  catch_discover_tests(${name} TEST_SPEC "[slow]" PROPERTIES LABELS slow)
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
