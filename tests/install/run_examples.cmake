# cmake -DTETHER_BUILD_DIR=... -DEXAMPLES_DIR=... -DWORK_DIR=... -DGENERATOR=... [-DSANITIZER_FLAGS=...] -P run_examples.cmake
# Installs tether into WORK_DIR/prefix, builds examples/ against it and checks what they print.
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})
run(${CMAKE_COMMAND} --install ${TETHER_BUILD_DIR} --prefix ${prefix})
foreach(f lib/cmake/tether/tetherConfig.cmake lib/cmake/tether/tetherConfigVersion.cmake include/tether/tether.hpp
          include/tether/version.hpp include/tether/system.hpp include/tether/analysis/lyapunov.hpp bin/tether)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()

set(example_flags)
if(SANITIZER_FLAGS)  # the installed libraries are instrumented: link the examples alike
  set(example_flags "-DCMAKE_CXX_FLAGS=${SANITIZER_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${SANITIZER_FLAGS}")
endif()
run(${CMAKE_COMMAND} -S ${EXAMPLES_DIR} -B ${WORK_DIR}/build -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${prefix} ${example_flags})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build -j 2)

run(${WORK_DIR}/build/lorenz_lyapunov)
message(STATUS "lorenz_lyapunov:\n${output}")
string(REGEX MATCH "lambda1 = ([-+0-9.]+)" _ "${output}")
# Sprott's 0.9056. Over T = 2000 the batch-means error of λ1 is 0.008 (printed; measured
# 0.9073 ± 0.0078); 0.04 is five of those, and far below what a broken tangent or QR gives (O(1)).
expect_near(lambda1 "${CMAKE_MATCH_1}" 0.9056 0.04)
string(REGEX MATCH "sum = ([-+0-9.]+)" _ "${output}")
# The divergence −(σ + 1 + β), an invariant of every block up to integration error.
expect_near(sum "${CMAKE_MATCH_1}" -13.6667 0.07)

run(${WORK_DIR}/build/equilibrium_report ${WORK_DIR}/report.h5)
message(STATUS "equilibrium_report:\n${output}")
if(NOT output MATCHES "centre" OR NOT output MATCHES "period 3167\\.8[0-9] s" OR NOT output MATCHES "period 88\\.8[0-9] s")
  message(FATAL_ERROR "equilibrium_report: expected a centre with periods 3167.8x s and 88.8x s")
endif()
if(NOT EXISTS ${WORK_DIR}/report.h5)
  message(FATAL_ERROR "equilibrium_report wrote no report.h5")
endif()
