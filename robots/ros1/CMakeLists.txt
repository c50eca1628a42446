# The ros1 robot is a roscpp node; Debian packages roscpp and the message headers, usable without
# catkin. Without them the rest of bearnav builds as usual.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(ROSCPP QUIET IMPORTED_TARGET GLOBAL roscpp)
endif()
if(NOT ROSCPP_FOUND OR NOT EXISTS /usr/include/sensor_msgs/Image.h OR
   NOT EXISTS /usr/include/nav_msgs/Odometry.h)
  message(STATUS "ros1 robot: roscpp or the message headers not found (apt-get install "
                 "libroscpp-dev libsensor-msgs-dev libnav-msgs-dev libgeometry-msgs-dev "
                 "libstd-msgs-dev); the ros1 plugin is not built")
  set(BEARNAV_HAVE_ROS1 OFF CACHE INTERNAL "the ros1 plugin is built")
  return()
endif()
bearnav_add_plugin(NAME ros1 SOURCES src/ros1_backend.cpp src/ros1_plugin.cpp
  LIBRARIES PkgConfig::ROSCPP bearnav::tools)  # draw_alignment, for the debug picture
target_include_directories(bearnav_plugin_ros1 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(bearnav_plugin_ros1 PRIVATE -Wall -Wextra)
set(BEARNAV_HAVE_ROS1 ON CACHE INTERNAL "the ros1 plugin is built")
