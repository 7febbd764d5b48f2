tether_test_suite(test_dynamics
  test_rigid_dumbbell.cpp
  test_periodic_orbit.cpp
  test_paper_dynamics.cpp
  test_dynamics_cli.cpp
)
# The CLI test runs the real executable.
target_compile_definitions(test_dynamics PRIVATE TETHER_EXECUTABLE="$<TARGET_FILE:tether>")
add_dependencies(test_dynamics tether)
