# The harness is built only with BEARNAV_BUILD_BENCHMARKS; its tests run the executable.
if(TARGET bearnav_bench)
  bearnav_add_test(NAME test_bench SOURCES test_bench.cpp)
  add_dependencies(test_bench bearnav_bench bearnav_plugin_orb bearnav_plugin_histogram)
endif()
