add_library(tether_analysis STATIC
  src/result_file.cpp
)
add_library(tether::analysis ALIAS tether_analysis)
target_include_directories(tether_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${HDF5_INCLUDE_DIRS})
target_compile_definitions(tether_analysis PUBLIC ${HDF5_DEFINITIONS})
target_link_libraries(tether_analysis PUBLIC tether::core ${HDF5_CXX_LIBRARIES} ${HDF5_HL_LIBRARIES} ${HDF5_LIBRARIES})
