add_executable(tether
  main.cpp
  cli/command_line.cpp
  commands/atmosphere.cpp
  commands/bench.cpp
  commands/equilibria.cpp
  commands/lyapunov.cpp
  commands/poincare.cpp
  commands/simulate.cpp
)
target_link_libraries(tether PRIVATE tether::analysis Boost::program_options OpenMP::OpenMP_CXX)
