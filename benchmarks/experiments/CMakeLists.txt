# The paper's closed-loop experiments on the simulated robot, run as `bearnav experiment ...`.
add_executable(bearnav_experiment experiments.cpp)
set_target_properties(bearnav_experiment PROPERTIES OUTPUT_NAME bearnav-experiment)
target_compile_options(bearnav_experiment PRIVATE -Wall -Wextra)
target_link_libraries(bearnav_experiment PRIVATE bearnav bearnav::tools)
install(TARGETS bearnav_experiment RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
