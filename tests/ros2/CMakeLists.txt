find_package(CycloneDDS QUIET)
if(NOT CycloneDDS_FOUND)
  # Without Cyclone the plugin is not built; the suite says so instead of vanishing.
  bearnav_add_test(NAME ros2_tests SOURCES ros2_without_cyclone_test.cpp)
  return()
endif()

enable_language(C)
# The test peer plays the robot with its own copy of the types, generated as rmw_cyclonedds
# expects them, so that it matches the plugin only if the plugin gets names and QoS right.
set(ros2_idl ${PROJECT_SOURCE_DIR}/robots/ros2/idl)
idlc_generate(TARGET bearnav_ros2_test_msgs
  FILES
    ${ros2_idl}/builtin_interfaces.idl
    ${ros2_idl}/std_msgs.idl
    ${ros2_idl}/geometry_msgs.idl
    ${ros2_idl}/sensor_msgs.idl
    ${ros2_idl}/nav_msgs.idl
  DEFAULT_EXTENSIBILITY final
  NO_TYPE_INFO)

bearnav_add_test(NAME ros2_tests SOURCES ros2_robot_test.cpp
  LIBRARIES bearnav_ros2_test_msgs CycloneDDS::ddsc PLUGINS ros2)
