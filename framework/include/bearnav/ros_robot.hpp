#pragma once
#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "bearnav/export.hpp"
#include "bearnav/robot.hpp"
#include "bearnav/ros_messages.hpp"

namespace bearnav {

// What the ROS robot backends (ros1 over roscpp, ros2 over DDS) share: one shape of parameters,
// read by one function, and one base class that keeps what their message callbacks deliver.

enum class RosVersion { One, Two };

// A ROS robot plugin's default parameters (JSON with comments): `own_members`, the backend's own
// members each followed by a comma ("" for none), then those every ROS robot has (namespace,
// topics, camera, operator_timeout, distance_deadband, debug, limits).
BEARNAV_API std::string ros_robot_default_params(const std::string& own_members);

struct RosRobotSettings {
  CameraInfo camera;
  // Resolved ROS names (the namespace in front); "" where the user switched a topic off.
  struct {
    std::string image, odometry, cmd_vel, operator_cmd_vel, teach_stop;
  } topics;
  struct {
    bool enabled = false;
    std::string image, vote;
  } debug;
  double operator_timeout = 0.0;
  double distance_deadband = 0.0;
  VelocityLimits limits;
};

// Reads the parameters every ROS robot has from `params` (complete, as merged over
// ros_robot_default_params; other keys are the caller's). Throws ParamError naming the key.
BEARNAV_API RosRobotSettings read_ros_robot_settings(const nlohmann::json& params,
                                                     RosVersion version);

// Throws ParamError at `pointer` unless `name` is an absolute ROS name ("/odom", "/a/b_2"):
// tokens of letters, digits and '_' joined by single '/', no trailing '/'; ROS 2 also forbids a
// token that starts with a digit. An empty name passes only where `may_be_empty`.
BEARNAV_API void check_absolute_ros_name(const std::string& name, const std::string& pointer,
                                         bool may_be_empty, RosVersion version);

// The state a ROS robot backend keeps from the messages it receives, the same whatever the
// transport: the newest camera frame, odometry through RosOdometryTracker, the operator's twist
// (zero once none came for operator_timeout) and the teach-stop latch. Stamps are receipt times
// on the backend's steady clock, so ages compare like with like whatever the robot's clock says.
// A subclass feeds the received_* functions from its transport and adds advance() and commands.
class BEARNAV_API RosRobotBackend : public RobotBackend {
 public:
  explicit RosRobotBackend(RosRobotSettings settings);

  bool simulated() const override { return false; }
  double now() const override;
  CameraInfo camera_info() const override { return settings_.camera; }
  CameraFrame camera_frame() override { return {image_.clone(), image_stamp_}; }
  std::optional<Odometry> odometry() override;
  std::optional<OperatorCommand> operator_command() override;
  std::optional<VelocityLimits> velocity_limits() const override { return settings_.limits; }

 protected:
  const RosRobotSettings& settings() const { return settings_; }
  // decode_ros_image's arguments but the camera, which is the configured one.
  void received_image(const std::string& encoding, int width, int height, std::size_t step,
                      const std::uint8_t* data, std::size_t size, const std::string& what);
  void received_odometry(double x, double y, double qx, double qy, double qz, double qw);
  void received_operator(double linear, double angular);
  void received_teach_stop(bool stop) { teach_stop_requested_ = teach_stop_requested_ || stop; }
  // "odometry on /odom (nav_msgs/Odometry, reliable, 1 publisher(s))", for describe_input.
  static std::string describe(const std::string& input, const std::string& topic,
                              const std::string& type_and_qos, int publishers);

 private:
  using Clock = std::chrono::steady_clock;
  RosRobotSettings settings_;
  RosOdometryTracker odometry_;
  const Clock::time_point epoch_ = Clock::now();
  cv::Mat image_;
  double image_stamp_ = 0.0;
  bool odometry_heard_ = false;
  Velocity operator_velocity_;
  std::optional<Clock::time_point> operator_heard_;
  bool teach_stop_requested_ = false;
};

}  // namespace bearnav
