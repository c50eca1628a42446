# The harness is built only with BEARNAV_BUILD_BENCHMARKS; its tests run the executable.
if(TARGET bearnav_bench)
  bearnav_add_test(NAME test_bench SOURCES test_bench.cpp PLUGINS orb histogram star brief)
  if(TARGET test_bench)
    add_dependencies(test_bench bearnav_bench bearnav_train_descriptor)
  endif()
  # A single-node Slurm cluster on loopback runs a sharded bench; skipped (77) without Slurm.
  add_test(NAME slurm_bench
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:bearnav_bench>
                   ${BEARNAV_SHARED_DIR})
  set_tests_properties(slurm_bench PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 200)
endif()
