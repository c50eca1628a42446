#include "bearnav/ros_robot.hpp"

#include <cctype>
#include <cmath>

#include "bearnav/error.hpp"
#include "bearnav/params.hpp"

namespace bearnav {
namespace {

bool valid_token(const std::string& token, RosVersion version) {
  if (token.empty()) return false;
  if (version == RosVersion::Two && std::isdigit(static_cast<unsigned char>(token[0])))
    return false;
  for (char c : token)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

// The resolved name of topic `key` of `section` ("/topics"), "" where it may be and is off.
std::string ros_topic(const Params& section, const std::string& pointer,
                      const std::string& ros_namespace, const std::string& key, bool may_be_off,
                      RosVersion version) {
  const std::string name = section.string(key);
  check_absolute_ros_name(name, pointer + "/" + key, may_be_off, version);
  return name.empty() ? "" : ros_namespace + name;
}

}  // namespace

std::string ros_robot_default_params(const std::string& own_members) {
  return "{" + own_members + R"json(
  // Put in front of every topic below, e.g. "/robot1"; "" for none.
  "namespace": "",
  // Absolute ROS topic names. operator_cmd_vel and teach_stop may be "" to switch them off.
  "topics": {
    "image": "/camera/image_raw",         // sensor_msgs/Image, mono8, rgb8 or bgr8
    "odometry": "/odom",                  // nav_msgs/Odometry
    "cmd_vel": "/cmd_vel",                // geometry_msgs/Twist, published by bearnav
    "operator_cmd_vel": "/joy_cmd_vel",   // geometry_msgs/Twist from the operator's teleop
    "teach_stop": "/teach_stop"           // std_msgs/Bool; true ends the teach
  },
  // The camera's frame size (every frame must have it) and horizontal field of view.
  "camera": {"width": 640, "height": 480, "hfov_deg": 60.0},
  // Seconds without an operator twist after which the operator's command is zero.
  "operator_timeout": 0.5,
  // Metres the odometry position must move before it counts as travelled distance.
  "distance_deadband": 0.01,
  // While repeating, publish the match picture (sensor_msgs/Image, bgr8: the local map above the
  // view, inliers green, the vote's curve) and the vote (std_msgs/Float32MultiArray: shift_px,
  // support, conclusive 0/1, bearing_rad, correction rad/s, distance m, map_index), each only
  // while someone subscribes.
  "debug": {"enabled": false, "image": "/bearnav/match_image", "vote": "/bearnav/vote"},
  // What bearnav may command (m/s, rad/s, m/s^2, rad/s^2): conservative until set for the robot.
  "limits": {"max_linear": 0.5, "max_angular": 1.0, "max_linear_accel": 0.5,
             "max_angular_accel": 1.0}
})json";
}

void check_absolute_ros_name(const std::string& name, const std::string& pointer,
                             bool may_be_empty, RosVersion version) {
  if (name.empty() && may_be_empty) return;
  const std::string expected =
      std::string("expected an absolute ROS ") + (version == RosVersion::One ? "1" : "2") +
      " name such as \"/odom\" (letters, digits, '_' between single '/'" +
      (version == RosVersion::Two ? ", no token starting with a digit" : "") +
      ", no trailing '/')" + (may_be_empty ? " or \"\" to switch it off" : "") + ", got \"" +
      name + "\"";
  if (name.size() < 2 || name[0] != '/') throw ParamError(pointer, expected);
  std::size_t start = 1;
  while (start <= name.size()) {
    const std::size_t slash = name.find('/', start);
    const std::size_t end = slash == std::string::npos ? name.size() : slash;
    if (!valid_token(name.substr(start, end - start), version)) throw ParamError(pointer, expected);
    start = end + 1;
  }
}

RosRobotSettings read_ros_robot_settings(const nlohmann::json& values, RosVersion version) {
  const Params params(values);
  RosRobotSettings settings;
  const Params camera(params.raw("camera"), "/camera");
  settings.camera = {camera.integer_in("width", 1, 16384), camera.integer_in("height", 1, 16384),
                     camera.number_in("hfov_deg", 1.0, 360.0) * M_PI / 180.0};
  const std::string ros_namespace = params.string("namespace");
  check_absolute_ros_name(ros_namespace, "/namespace", true, version);
  const Params topics(params.raw("topics"), "/topics");
  const auto topic = [&](const char* key, bool may_be_off) {
    return ros_topic(topics, "/topics", ros_namespace, key, may_be_off, version);
  };
  settings.topics = {topic("image", false), topic("odometry", false), topic("cmd_vel", false),
                     topic("operator_cmd_vel", true), topic("teach_stop", true)};
  if (settings.topics.operator_cmd_vel == settings.topics.cmd_vel)
    throw ParamError("/topics/operator_cmd_vel",
                     "must differ from topics/cmd_vel, or bearnav reads its own commands back "
                     "as the operator's");
  const Params debug(params.raw("debug"), "/debug");
  settings.debug.enabled = debug.boolean("enabled");
  settings.debug.image = ros_topic(debug, "/debug", ros_namespace, "image", false, version);
  settings.debug.vote = ros_topic(debug, "/debug", ros_namespace, "vote", false, version);
  settings.operator_timeout = params.positive_number("operator_timeout");
  settings.distance_deadband = params.number_in("distance_deadband", 0.0, 1.0);
  const Params limits(params.raw("limits"), "/limits");
  settings.limits = {limits.positive_number("max_linear"), limits.positive_number("max_angular"),
                     limits.positive_number("max_linear_accel"),
                     limits.positive_number("max_angular_accel")};
  return settings;
}

RosRobotBackend::RosRobotBackend(RosRobotSettings settings)
    : settings_(std::move(settings)), odometry_(settings_.distance_deadband) {}

double RosRobotBackend::now() const {
  return std::chrono::duration<double>(Clock::now() - epoch_).count();
}

std::optional<Odometry> RosRobotBackend::odometry() {
  if (!odometry_heard_) return std::nullopt;
  return odometry_.current();
}

std::optional<OperatorCommand> RosRobotBackend::operator_command() {
  if (settings_.topics.operator_cmd_vel.empty()) return std::nullopt;
  OperatorCommand command;
  const bool fresh =
      operator_heard_ &&
      std::chrono::duration<double>(Clock::now() - *operator_heard_).count() <=
          settings_.operator_timeout;
  if (fresh) command.velocity = operator_velocity_;
  command.finished = teach_stop_requested_;
  return command;
}

void RosRobotBackend::received_image(const std::string& encoding, int width, int height,
                                     std::size_t step, const std::uint8_t* data, std::size_t size,
                                     const std::string& what) {
  image_ = decode_ros_image(encoding, width, height, step, data, size, settings_.camera, what);
  image_stamp_ = now();
}

void RosRobotBackend::received_odometry(double x, double y, double qx, double qy, double qz,
                                        double qw) {
  odometry_.update({x, y, yaw_from_quaternion(qx, qy, qz, qw)}, now());
  odometry_heard_ = true;
}

void RosRobotBackend::received_operator(double linear, double angular) {
  operator_velocity_ = {linear, angular};
  operator_heard_ = Clock::now();
}

std::string RosRobotBackend::describe(const std::string& input, const std::string& topic,
                                      const std::string& type_and_qos, int publishers) {
  return input + " on " + topic + " (" + type_and_qos + ", " +
         (publishers > 0 ? std::to_string(publishers) + " publisher(s)"
                         : std::string("no publisher")) +
         ")";
}

}  // namespace bearnav
