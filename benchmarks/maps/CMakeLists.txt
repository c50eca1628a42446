# Writes a 1 km map (5,000 local maps of 500 ORB-sized features) and times loading it:
# `bearnav-map-bench [--maps N] [--features N] [--dir DIR]`.
add_executable(bearnav-map-bench map_load_bench.cpp)
target_link_libraries(bearnav-map-bench PRIVATE bearnav)
install(TARGETS bearnav-map-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
