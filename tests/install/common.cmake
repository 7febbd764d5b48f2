# Helpers of the install and subproject checks (run_examples.cmake, subproject.cmake).
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "failed (${status}): ${ARGN}\n${out}\n${err}")
  endif()
  set(output "${out}" PARENT_SCOPE)
endfunction()

# |value - expected| <= tolerance, or fail naming the quantity (CMake's math is integer-only).
function(expect_near name value expected tolerance)
  if(value STREQUAL "")
    message(FATAL_ERROR "${name}: no value in the output")
  endif()
  execute_process(COMMAND /usr/bin/python3 -c "import sys; v, e, t = map(float, sys.argv[1:]); sys.exit(0 if abs(v - e) <= t else 1)"
                          ${value} ${expected} ${tolerance} RESULT_VARIABLE bad)
  if(bad)
    message(FATAL_ERROR "${name} = ${value}, expected ${expected} within ${tolerance}")
  endif()
  message(STATUS "${name} = ${value} (expected ${expected} within ${tolerance})")
endfunction()
