tether_test_suite(test_environment
  test_full_model_environment.cpp
  test_gravity.cpp
  test_atmosphere.cpp
  test_solar.cpp
  test_heating.cpp
)
