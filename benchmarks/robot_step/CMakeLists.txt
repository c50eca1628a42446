# `bearnav robot-timing`: the per-step cost of a robot backend, created by name like any plugin.
add_executable(bearnav_robot_timing robot_timing.cpp)
set_target_properties(bearnav_robot_timing PROPERTIES OUTPUT_NAME bearnav-robot-timing)
target_compile_options(bearnav_robot_timing PRIVATE -Wall -Wextra)
target_link_libraries(bearnav_robot_timing PRIVATE bearnav::bearnav)
install(TARGETS bearnav_robot_timing RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
