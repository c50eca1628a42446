# What the ROS robot backends share (framework/include/bearnav/ros_robot.hpp, ros_debug.hpp),
# tested without any ROS or DDS installed.
bearnav_add_test(NAME ros_robot_common_test SOURCES ros_robot_common_test.cpp)
