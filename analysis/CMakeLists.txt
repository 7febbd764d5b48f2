add_library(tether_analysis INTERFACE)
add_library(tether::analysis ALIAS tether_analysis)
target_include_directories(tether_analysis INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tether_analysis INTERFACE tether::core)
