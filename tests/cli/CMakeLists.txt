tether_test_suite(test_cli test_cli.cpp)
target_compile_definitions(test_cli PRIVATE TETHER_BINARY="$<TARGET_FILE:tether>")
add_dependencies(test_cli tether)
