tether_test_suite(test_equilibria
  test_equilibria.cpp
  test_full_equilibria.cpp
  test_equilibria_cli.cpp
)
