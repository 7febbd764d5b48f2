tether_test_suite(test_cli test_cli.cpp test_failures.cpp test_work_counters_cli.cpp)
