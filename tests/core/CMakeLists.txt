tether_test_suite(test_core
  test_case.cpp
  test_full_model.cpp
  test_full_model_jacobian.cpp
  test_integrator.cpp
  test_kepler.cpp
  test_reduced_model.cpp
)
