tether_test_suite(test_equilibria
  test_equilibria.cpp
  test_full_equilibria.cpp
  test_equilibria_cli.cpp
)
# The CLI test runs the real executable.
target_compile_definitions(test_equilibria PRIVATE TETHER_EXECUTABLE="$<TARGET_FILE:tether>")
add_dependencies(test_equilibria tether)
