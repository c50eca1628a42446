# The paper's closed-loop experiments on the simulated robot, run as `bearnav experiment ...`.
add_executable(bearnav_experiment experiments.cpp robustness.cpp)
set_target_properties(bearnav_experiment PROPERTIES OUTPUT_NAME bearnav-experiment)
target_compile_options(bearnav_experiment PRIVATE -Wall -Wextra)
# The scenario and variant configs of `experiment robustness` when --configs is not given.
target_compile_definitions(bearnav_experiment PRIVATE
  BEARNAV_ROBUSTNESS_CONFIGS="${PROJECT_SOURCE_DIR}/configs/robustness")
target_link_libraries(bearnav_experiment PRIVATE bearnav bearnav::tools)
install(TARGETS bearnav_experiment RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
