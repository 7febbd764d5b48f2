# tether::analysis: the algorithms over the system interface, header-only (Eigen and Boost
# headers; no HDF5, no tether library to link).
add_library(tether_analysis INTERFACE)
add_library(tether::analysis ALIAS tether_analysis)
set_target_properties(tether_analysis PROPERTIES EXPORT_NAME analysis)
target_include_directories(tether_analysis INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tether_analysis INTERFACE tether_headers)

# tether::io: the self-describing HDF5 result files (result_file.hpp).
if(TETHER_WITH_HDF5)
  add_library(tether_io STATIC src/result_file.cpp)
  add_library(tether::io ALIAS tether_io)
  set_target_properties(tether_io PROPERTIES EXPORT_NAME io)
  target_link_libraries(tether_io PUBLIC tether_analysis tether_core hdf5::hdf5_cpp hdf5::hdf5 PRIVATE hdf5::hdf5_hl)
endif()
