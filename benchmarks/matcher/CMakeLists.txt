# `bearnav match-bench` runs this executable git-style: every matcher path next to cv::BFMatcher,
# and the whole repeat step per frontend. It links the framework and its tools library only; plugins load by name.
add_executable(bearnav_match_bench match_bench.cpp)
set_target_properties(bearnav_match_bench PROPERTIES OUTPUT_NAME bearnav-match-bench)
target_compile_options(bearnav_match_bench PRIVATE -Wall -Wextra)
target_link_libraries(bearnav_match_bench PRIVATE bearnav::bearnav bearnav_tools)
install(TARGETS bearnav_match_bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
