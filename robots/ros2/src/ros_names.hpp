#pragma once
#include <string>

namespace bearnav::ros2 {

// Throws ParamError at `pointer` unless `name` is an absolute ROS 2 name ("/odom", "/a/b_2"):
// tokens of letters, digits and '_' that do not start with a digit, joined by single '/'. An empty
// name is accepted only where `may_be_empty` (a topic the user switched off).
void check_absolute_ros_name(const std::string& name, const std::string& pointer,
                             bool may_be_empty);

// The DDS topic rmw_cyclonedds uses for a ROS topic in a namespace: "rt" + namespace + topic.
std::string dds_topic_name(const std::string& ros_namespace, const std::string& ros_topic);
// The ROS name a user configured back from its DDS topic ("rt/robot1/odom" -> "/robot1/odom").
std::string ros_topic_name(const std::string& dds_topic);

}  // namespace bearnav::ros2
