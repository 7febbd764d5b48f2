# cmake -DTETHER_SOURCE_DIR=... -DWORK_DIR=... -DGENERATOR=... -P subproject.cmake
# Configures subproject/ (add_subdirectory of tether) without HDF5 and OpenMP and checks that
# none of tether's flags reach the user's target. Configure only: install_examples compiles
# and runs the same header-only example against the installed package.
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

file(REMOVE_RECURSE ${WORK_DIR})
run(${CMAKE_COMMAND} -S ${CMAKE_CURRENT_LIST_DIR}/subproject -B ${WORK_DIR} -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DTETHER_SOURCE_DIR=${TETHER_SOURCE_DIR} -DCMAKE_EXPORT_COMPILE_COMMANDS=ON
    -DCMAKE_DISABLE_FIND_PACKAGE_HDF5=TRUE -DCMAKE_DISABLE_FIND_PACKAGE_OpenMP=TRUE)

file(READ ${WORK_DIR}/compile_commands.json commands)
string(REGEX MATCH "\"command\": \"[^\"]*lorenz_lyapunov.cpp[^\"]*\"" lorenz "${commands}")
string(REGEX MATCH "\"command\": \"[^\"]*src/case.cpp[^\"]*\"" core "${commands}")
if(NOT lorenz OR NOT core MATCHES "-fno-math-errno")
  message(FATAL_ERROR "compile_commands.json lacks the example, or tether's own flags: ${lorenz}\n${core}")
endif()
foreach(flag -fno-math-errno -march -fno-trapping-math EIGEN_MAX)
  if(lorenz MATCHES "${flag}")
    message(FATAL_ERROR "tether passed ${flag} to a user's target: ${lorenz}")
  endif()
endforeach()

