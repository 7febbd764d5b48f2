# The installed package as a third party meets it: `cmake --install` into a fresh prefix,
# examples/ configured against it with CMAKE_PREFIX_PATH, built and run (run_examples.cmake).
# About a minute on 2 cores, mostly compiling the two examples.
# A sanitizer build installs instrumented libraries, which its users must link with the same
# -fsanitize flags: the examples get them too.
string(REGEX MATCHALL "-fsanitize=[^ ]+" tether_sanitizer_flags "${CMAKE_CXX_FLAGS}")
string(REPLACE ";" " " tether_sanitizer_flags "${tether_sanitizer_flags}")
add_test(NAME install_examples
         COMMAND ${CMAKE_COMMAND}
                 -DTETHER_BUILD_DIR=${PROJECT_BINARY_DIR}
                 "-DSANITIZER_FLAGS=${tether_sanitizer_flags}"
                 -DEXAMPLES_DIR=${PROJECT_SOURCE_DIR}/examples
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_examples.cmake)
set_tests_properties(install_examples PROPERTIES LABELS fast TIMEOUT 600)

# tether as a header-only user's subproject: configured without HDF5 and OpenMP, no flag
# passed on (subproject.cmake). Configure only, about 10 s.
add_test(NAME subproject_header_only
         COMMAND ${CMAKE_COMMAND}
                 -DTETHER_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/subproject
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/subproject.cmake)
set_tests_properties(subproject_header_only PROPERTIES LABELS fast TIMEOUT 600)
