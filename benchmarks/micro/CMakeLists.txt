# Per-frame costs of the repeat loop that do not depend on a frontend: matching and voting.
# (Detect+describe per frontend lives in benchmarks/frontends.)
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found; skipping benchmarks/micro")
  return()
endif()
add_executable(bearnav_micro_bench micro_bench.cpp)
target_compile_options(bearnav_micro_bench PRIVATE -Wall -Wextra)
target_link_libraries(bearnav_micro_bench PRIVATE bearnav::bearnav benchmark::benchmark)
# The voting plugin is loaded from the build tree like any user's plugin.
target_compile_definitions(bearnav_micro_bench PRIVATE
  BEARNAV_MICRO_PLUGIN_DIR="${BEARNAV_BUILD_PLUGIN_DIR}")
