add_executable(tether
  main.cpp
  cli/command_line.cpp
  commands/atmosphere.cpp
  commands/bench.cpp
  commands/bifurcation.cpp
  commands/equilibria.cpp
  commands/lyapunov.cpp
  commands/merge.cpp
  commands/poincare.cpp
  commands/simulate.cpp
  sweep/bifurcation_file.cpp
  sweep/checkpoint.cpp
  sweep/driver.cpp
  sweep/grid.cpp
  sweep/progress.cpp
)
target_link_libraries(tether PRIVATE tether::analysis Boost::program_options OpenMP::OpenMP_CXX)
# The sweep driver splits the grid over MPI ranks when built with TETHER_WITH_MPI=ON.
if(TETHER_WITH_MPI)
  target_compile_definitions(tether PRIVATE TETHER_WITH_MPI)
  target_link_libraries(tether PRIVATE MPI::MPI_CXX)
endif()
