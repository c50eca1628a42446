# `bearnav match-bench` runs this executable git-style: every matcher path next to cv::BFMatcher,
# and the whole repeat step per frontend. It links the framework only; plugins load by name.
get_filename_component(BEARNAV_MATCH_BENCH_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)
add_executable(bearnav_match_bench match_bench.cpp)
set_target_properties(bearnav_match_bench PROPERTIES OUTPUT_NAME bearnav-match-bench)
target_compile_options(bearnav_match_bench PRIVATE -Wall -Wextra)
target_compile_definitions(bearnav_match_bench PRIVATE
  BEARNAV_SHARED_DIR="${BEARNAV_MATCH_BENCH_SHARED_DIR}")
target_link_libraries(bearnav_match_bench PRIVATE bearnav::bearnav)
install(TARGETS bearnav_match_bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
