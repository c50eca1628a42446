# Writes 0.1, 1 and 10 km maps of 500 ORB-sized features per local map and prints open time and
# peak RSS of each, and of a replay of a 10 km repeat's lookups: `bearnav-map-bench --help`.
add_executable(bearnav-map-bench map_load_bench.cpp)
target_link_libraries(bearnav-map-bench PRIVATE bearnav)
install(TARGETS bearnav-map-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
