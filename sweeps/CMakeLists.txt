# tether::sweep: the batch sweep driver (grid, checkpoint and resume, threads and MPI ranks,
# progress) generic over a point task, and the point tasks with their file layouts: the
# orbit diagram of `tether bifurcation`, the chaos-indicator map of `tether map`. Its
# headers are installed as tether/sweep/*.hpp.
add_library(tether_sweep STATIC
  cli/options.cpp
  sweep/bifurcation_file.cpp
  sweep/checkpoint.cpp
  sweep/driver.cpp
  sweep/grid.cpp
  sweep/interrupt.cpp
  sweep/map_task.cpp
  sweep/orbit_diagram_task.cpp
  sweep/progress.cpp
)
add_library(tether::sweep ALIAS tether_sweep)
set_target_properties(tether_sweep PROPERTIES EXPORT_NAME sweep)
target_include_directories(tether_sweep PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/tether>)
# hdf5_hl: the dimension scales of /map's integer and string datasets (map_task.cpp).
target_link_libraries(tether_sweep PUBLIC tether_io PRIVATE OpenMP::OpenMP_CXX hdf5::hdf5_hl)
# The sweep driver splits the grid over MPI ranks when built with TETHER_WITH_MPI=ON.
if(TETHER_WITH_MPI)
  target_compile_definitions(tether_sweep PRIVATE TETHER_WITH_MPI)
  target_link_libraries(tether_sweep PRIVATE MPI::MPI_CXX)
endif()

# The subcommands, a library so that the Python module (python/) runs the very same code.
add_library(tether_commands STATIC
  cli/command_line.cpp
  commands/atmosphere.cpp
  commands/bench.cpp
  commands/bifurcation.cpp
  commands/equilibria.cpp
  commands/failure.cpp
  commands/lyapunov.cpp
  commands/map.cpp
  commands/merge.cpp
  commands/poincare.cpp
  commands/simulate.cpp
  commands/sweep_command.cpp
)
# lyapunov runs an ensemble's starts on OpenMP threads.
target_link_libraries(tether_commands PUBLIC tether_sweep Boost::program_options PRIVATE OpenMP::OpenMP_CXX)

add_executable(tether main.cpp)
target_link_libraries(tether PRIVATE tether_commands)
# An installed tether keeps the directories of the libraries it was linked with (HDF5, MPI).
set_target_properties(tether PROPERTIES INSTALL_RPATH_USE_LINK_PATH TRUE)
