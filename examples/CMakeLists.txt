# A project that uses an installed tether, as a third party would:
#   cmake -S examples -B build/examples -DCMAKE_PREFIX_PATH=<tether's install prefix>
#   cmake --build build/examples
# tests/install runs exactly this against a fresh `cmake --install` (ctest: install_examples).
cmake_minimum_required(VERSION 3.25)
project(tether_examples LANGUAGES C CXX)  # C: FindHDF5's C component, for tether::io

find_package(tether 0.1 CONFIG REQUIRED COMPONENTS analysis core io)

# A user-defined system through the header-only algorithms: no tether library is linked.
add_executable(lorenz_lyapunov lorenz_lyapunov.cpp)
target_link_libraries(lorenz_lyapunov PRIVATE tether::analysis)

# A tether model (tether::core) through the same algorithms, its report saved with tether::io.
add_executable(equilibrium_report equilibrium_report.cpp)
target_link_libraries(equilibrium_report PRIVATE tether::core tether::analysis tether::io)
