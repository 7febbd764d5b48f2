tether_test_suite(test_dynamics
  test_rigid_dumbbell.cpp
  test_periodic_orbit.cpp
  test_paper_dynamics.cpp
  test_full_lyapunov.cpp
  test_dynamics_cli.cpp
)
