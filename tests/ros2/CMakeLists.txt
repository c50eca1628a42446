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

# The interop test against a robot on eProsima Fast DDS (ROS 2's default middleware), when Fast
# DDS is installed (apt-get install libfastrtps-dev libfastcdr-dev).
find_package(fastcdr QUIET)
find_package(fastrtps QUIET)
if(NOT fastrtps_FOUND OR NOT fastcdr_FOUND)
  message(STATUS "ros2 tests: Fast DDS not found (apt-get install libfastrtps-dev libfastcdr-dev); "
                 "the Fast DDS interop test is skipped")
  bearnav_add_test(NAME ros2_fastdds_test SOURCES ros2_without_fastdds_test.cpp)
  return()
endif()
# Wire compatibility does not change under sanitizers, and the sanitized build runs the backend in
# the tests above: the interop test (a minute of CI with its build) runs in the plain build only.
string(TOUPPER "${CMAKE_BUILD_TYPE}" build_type)
if("${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${build_type}}" MATCHES "-fsanitize=")
  message(STATUS "ros2 tests: the Fast DDS interop test runs in the build without sanitizers")
  return()
endif()
add_executable(bearnav_ros2_fastdds_robot fastdds_robot.cpp)
target_link_libraries(bearnav_ros2_fastdds_robot PRIVATE bearnav_test_support fastrtps fastcdr)
bearnav_add_test(NAME ros2_fastdds_test SERIAL SOURCES fastdds_interop_test.cpp PLUGINS ros2 orb histogram)
target_compile_definitions(ros2_fastdds_test PRIVATE
  BEARNAV_FASTDDS_TEST_ROBOT="$<TARGET_FILE:bearnav_ros2_fastdds_robot>")
add_dependencies(ros2_fastdds_test bearnav_ros2_fastdds_robot bearnav_cli)
