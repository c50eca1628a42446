# The ros2 robot talks to ROS 2 nodes over Eclipse Cyclone DDS directly, so it needs Cyclone (not
# ROS). Without it the rest of bearnav builds as usual.
find_package(CycloneDDS QUIET)
if(NOT CycloneDDS_FOUND)
  message(STATUS "ros2 robot: Cyclone DDS not found (apt-get install cyclonedds-dev "
                 "cyclonedds-tools); the ros2 plugin is not built")
  return()
endif()

# idlc emits C.
enable_language(C)

# rmw_cyclonedds exchanges final, XCDR1 types and announces no XTypes type information; generating
# ours the same way keeps a wrong type name from matching anyway (which it would with type info on
# both sides).
idlc_generate(TARGET bearnav_ros2_msgs
  FILES
    ${CMAKE_CURRENT_SOURCE_DIR}/idl/builtin_interfaces.idl
    ${CMAKE_CURRENT_SOURCE_DIR}/idl/std_msgs.idl
    ${CMAKE_CURRENT_SOURCE_DIR}/idl/geometry_msgs.idl
    ${CMAKE_CURRENT_SOURCE_DIR}/idl/sensor_msgs.idl
    ${CMAKE_CURRENT_SOURCE_DIR}/idl/nav_msgs.idl
  DEFAULT_EXTENSIBILITY final
  NO_TYPE_INFO)

bearnav_add_plugin(NAME ros2 SOURCES
  src/dds_participant.cpp
  src/ros2_backend.cpp
  src/ros2_plugin.cpp
  LIBRARIES bearnav_ros2_msgs CycloneDDS::ddsc bearnav::tools)  # tools: the debug picture
target_include_directories(bearnav_plugin_ros2 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(bearnav_plugin_ros2 PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)
# The generated type descriptors stay private to the plugin, like its C++ symbols.
set_target_properties(bearnav_plugin_ros2 PROPERTIES C_VISIBILITY_PRESET hidden)
