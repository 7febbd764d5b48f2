# The Python module `import tether` (README, "Python"): the package python/tether/ and its
# compiled part _tether, which runs the command line's own subcommands (tether_commands)
# in-process. Both are assembled in build/<preset>/python/tether, so that after a build
#   PYTHONPATH=build/release/python /usr/bin/python3 -c "import tether"
# works, and cmake --install puts the same package under <prefix>/${TETHER_INSTALL_PYTHONDIR}.
pybind11_add_module(_tether MODULE NO_EXTRAS src/module.cpp)
target_link_libraries(_tether PRIVATE tether_commands)
set_target_properties(_tether PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/tether"
                                         INSTALL_RPATH_USE_LINK_PATH TRUE)

set(tether_python_sources tether/__init__.py)
set(tether_python_copies)
foreach(f IN LISTS tether_python_sources)
  add_custom_command(OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/${f}"
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different "${CMAKE_CURRENT_SOURCE_DIR}/${f}"
                             "${CMAKE_CURRENT_BINARY_DIR}/${f}"
                     DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${f}")
  list(APPEND tether_python_copies "${CMAKE_CURRENT_BINARY_DIR}/${f}")
endforeach()
# `cmake --build build/release --target tether_python` builds the importable package.
add_custom_target(tether_python ALL DEPENDS ${tether_python_copies})
add_dependencies(tether_python _tether)

if(TETHER_INSTALL)
  set(TETHER_INSTALL_PYTHONDIR "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
      CACHE STRING "Where the Python package tether is installed, relative to the prefix (add it to PYTHONPATH)")
  install(TARGETS _tether LIBRARY DESTINATION "${TETHER_INSTALL_PYTHONDIR}/tether" COMPONENT tether_python)
  install(FILES ${tether_python_sources} DESTINATION "${TETHER_INSTALL_PYTHONDIR}/tether" COMPONENT tether_python)
endif()

# The pytest suite (python/tests), one ctest; it runs the built `tether` program beside the
# module to compare their files.
if(TETHER_BUILD_TESTS)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest, h5py, numpy" RESULT_VARIABLE tether_no_pytest
                  OUTPUT_QUIET ERROR_QUIET)
  if(tether_no_pytest)
    message(STATUS "tether: python3-pytest, python3-h5py or python3-numpy missing: the ctest python_module is not "
                   "registered (scripts/setup installs them)")
  else()
    add_test(NAME python_module COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                                        "${CMAKE_CURRENT_SOURCE_DIR}/tests")
    set(tether_python_test_environment "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "TETHER_EXECUTABLE=$<TARGET_FILE:tether>"
                                       "TETHER_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "TETHER_BUILD_DIR=${PROJECT_BINARY_DIR}")
    # Under AddressSanitizer (the asan preset) the interpreter is not instrumented: the ASan
    # runtime must be loaded before it, with libstdc++ (else ASan finds no __cxa_throw to
    # intercept and aborts at the module's first C++ exception), and the interpreter's own
    # allocations are not ours to report as leaks.
    if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address")
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE tether_libasan
                      OUTPUT_STRIP_TRAILING_WHITESPACE)
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so OUTPUT_VARIABLE tether_libstdcxx
                      OUTPUT_STRIP_TRAILING_WHITESPACE)
      list(APPEND tether_python_test_environment "LD_PRELOAD=${tether_libasan}:${tether_libstdcxx}"
                                                 "ASAN_OPTIONS=detect_leaks=0")
    endif()
    set_tests_properties(python_module PROPERTIES LABELS fast TIMEOUT 900
      ENVIRONMENT "${tether_python_test_environment}")
  endif()
endif()
