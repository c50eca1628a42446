# The harness is built only with BEARNAV_BUILD_BENCHMARKS; its tests run the executable.
if(TARGET bearnav_bench)
  bearnav_add_test(NAME test_bench SOURCES test_bench.cpp PLUGINS orb histogram)
  if(TARGET test_bench)
    add_dependencies(test_bench bearnav_bench)
  endif()
endif()
