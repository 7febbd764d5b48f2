# Install rules and the CMake package (after cmake-init's install-rules.cmake):
#   cmake --install build/release --prefix P
# installs the headers, the libraries, the `tether` program and P/lib/cmake/tether, so that
#   find_package(tether 0.1 CONFIG REQUIRED [COMPONENTS core analysis io sweep])
# gives tether::analysis (header-only), tether::core, tether::io (HDF5) and tether::sweep.
# Each component is its own export set, so that a user of the header-only part finds only
# Eigen and Boost, never HDF5, OpenMP or MPI.
include(CMakePackageConfigHelpers)

set(TETHER_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/tether"
    CACHE STRING "Where the tether CMake package files are installed, relative to the prefix")
mark_as_advanced(TETHER_INSTALL_CMAKEDIR)

install(DIRECTORY libtether/include/ analysis/include/ DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
        COMPONENT tether_development FILES_MATCHING PATTERN "*.hpp")
install(FILES "${PROJECT_BINARY_DIR}/libtether/generated/tether/version.hpp"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/tether" COMPONENT tether_development)

install(TARGETS tether_headers tether_analysis tether_core EXPORT tether-core-targets
        ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}" COMPONENT tether_development)
install(EXPORT tether-core-targets NAMESPACE tether:: DESTINATION "${TETHER_INSTALL_CMAKEDIR}"
        COMPONENT tether_development)
set(TETHER_INSTALLED_COMPONENTS core analysis)

if(TETHER_WITH_HDF5)
  install(TARGETS tether_io EXPORT tether-io-targets
          ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}" COMPONENT tether_development)
  install(EXPORT tether-io-targets NAMESPACE tether:: DESTINATION "${TETHER_INSTALL_CMAKEDIR}"
          COMPONENT tether_development)
  list(APPEND TETHER_INSTALLED_COMPONENTS io)
endif()

if(TETHER_BUILD_PROGRAM)
  install(DIRECTORY sweeps/sweep/ DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/tether/sweep"
          COMPONENT tether_development FILES_MATCHING PATTERN "*.hpp")
  install(TARGETS tether_sweep tether EXPORT tether-sweep-targets
          ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}" COMPONENT tether_development
          RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}" COMPONENT tether_runtime)
  install(EXPORT tether-sweep-targets NAMESPACE tether:: DESTINATION "${TETHER_INSTALL_CMAKEDIR}"
          COMPONENT tether_development)
  list(APPEND TETHER_INSTALLED_COMPONENTS sweep)
  install(DIRECTORY sweeps/cases/ DESTINATION "${CMAKE_INSTALL_DATADIR}/tether/cases" COMPONENT tether_runtime)
endif()

configure_package_config_file(cmake/tetherConfig.cmake.in "${PROJECT_BINARY_DIR}/tetherConfig.cmake"
                              INSTALL_DESTINATION "${TETHER_INSTALL_CMAKEDIR}")
# 0.x: a minor release may change the API, so only the same minor version is compatible.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/tetherConfigVersion.cmake" COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/tetherConfig.cmake" "${PROJECT_BINARY_DIR}/tetherConfigVersion.cmake"
        DESTINATION "${TETHER_INSTALL_CMAKEDIR}" COMPONENT tether_development)
