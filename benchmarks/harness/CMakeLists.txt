# `bearnav bench` runs this executable git-style; it depends on the framework only.
add_executable(bearnav_bench
  main.cpp bench_config.cpp dataset.cpp gating.cpp night.cpp runner.cpp report.cpp shard.cpp slurm.cpp)
set_target_properties(bearnav_bench PROPERTIES OUTPUT_NAME bearnav-bench)
target_compile_options(bearnav_bench PRIVATE -Wall -Wextra)
target_link_libraries(bearnav_bench PRIVATE bearnav::bearnav bearnav::tools)
install(TARGETS bearnav_bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# `bearnav train-descriptor` (GRIEF): evolves BRIEF's comparison pairs on the same pair sets.
add_executable(bearnav_train_descriptor train_descriptor.cpp dataset.cpp)
set_target_properties(bearnav_train_descriptor PROPERTIES OUTPUT_NAME bearnav-train-descriptor)
target_compile_options(bearnav_train_descriptor PRIVATE -Wall -Wextra)
target_link_libraries(bearnav_train_descriptor PRIVATE bearnav::bearnav bearnav::tools)
install(TARGETS bearnav_train_descriptor RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
