#include "ros_names.hpp"

#include <cctype>

#include "bearnav/error.hpp"

namespace bearnav::ros2 {
namespace {

bool valid_token(const std::string& token) {
  if (token.empty() || std::isdigit(static_cast<unsigned char>(token[0]))) return false;
  for (char c : token)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

}  // namespace

void check_absolute_ros_name(const std::string& name, const std::string& pointer,
                             bool may_be_empty) {
  if (name.empty() && may_be_empty) return;
  const std::string expected =
      "expected an absolute ROS 2 name such as \"/odom\" (letters, digits, '_' between single "
      "'/', no trailing '/')" +
      std::string(may_be_empty ? " or \"\" to switch it off" : "") + ", got \"" + name + "\"";
  if (name.size() < 2 || name[0] != '/') throw ParamError(pointer, expected);
  std::size_t start = 1;
  while (start <= name.size()) {
    const std::size_t slash = name.find('/', start);
    const std::size_t end = slash == std::string::npos ? name.size() : slash;
    if (!valid_token(name.substr(start, end - start))) throw ParamError(pointer, expected);
    start = end + 1;
  }
}

std::string dds_topic_name(const std::string& ros_namespace, const std::string& ros_topic) {
  return "rt" + ros_namespace + ros_topic;
}

std::string ros_topic_name(const std::string& dds_topic) {
  return dds_topic.rfind("rt/", 0) == 0 ? dds_topic.substr(2) : dds_topic;
}

}  // namespace bearnav::ros2
