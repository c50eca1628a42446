# Loopback ROS 1 tests: each starts its own rosmaster on a free 127.0.0.1 port and a test robot
# node, then runs bearnav teach and repeat against them.
if(NOT BEARNAV_HAVE_ROS1)
  return()
endif()
find_program(BEARNAV_ROSMASTER rosmaster)
if(NOT BEARNAV_ROSMASTER)
  message(STATUS "ros1 tests: rosmaster not found (apt-get install python3-rosmaster); skipped")
  return()
endif()
add_executable(bearnav_ros1_test_robot test_robot_node.cpp)
target_link_libraries(bearnav_ros1_test_robot PRIVATE bearnav_test_support PkgConfig::ROSCPP)
bearnav_add_test(NAME ros1_robot_test SERIAL SOURCES ros1_robot_test.cpp)
target_compile_definitions(ros1_robot_test PRIVATE
  BEARNAV_ROSMASTER="${BEARNAV_ROSMASTER}"
  BEARNAV_ROS1_TEST_ROBOT="$<TARGET_FILE:bearnav_ros1_test_robot>")
add_dependencies(ros1_robot_test bearnav_ros1_test_robot bearnav_cli bearnav_plugin_ros1)
