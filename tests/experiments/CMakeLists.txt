# `bearnav experiment robustness` on its smallest matrix; built only with the benchmarks.
if(TARGET bearnav_experiment)
  bearnav_add_script_test(NAME experiment_robustness SCRIPT robustness_test.sh
                          PLUGINS sim orb histogram)
  if(TEST experiment_robustness)
    set_tests_properties(experiment_robustness PROPERTIES TIMEOUT 120)
  endif()
endif()
