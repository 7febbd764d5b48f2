tether_test_suite(test_core
  test_kepler.cpp
)
