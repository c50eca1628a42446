#pragma once
#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "bearnav/observer.hpp"
#include "bearnav/robot.hpp"
#include "bearnav/ros_messages.hpp"

namespace bearnav::ros1 {

extern const char* const kDefaultParams;

// A live ROS 1 robot reached through roscpp, with the ros2 robot's topics and parameters. The
// master is ROS_MASTER_URI's. roscpp cannot initialise again after ros::shutdown, so a process has
// one ros1 backend at most; advance() runs the callbacks that arrived since the last call.
class Ros1Backend : public RobotBackend {
 public:
  explicit Ros1Backend(const nlohmann::json& params);
  // Sends a zero twist, so that the robot stops even when the engine could not.
  ~Ros1Backend() override;

  bool simulated() const override { return false; }
  double now() const override;
  void advance(double dt) override;
  CameraInfo camera_info() const override { return settings_.camera; }
  CameraFrame camera_frame() override { return {image_.clone(), image_stamp_}; }
  std::optional<Odometry> odometry() override;
  void command_velocity(const Velocity& velocity) override;
  std::optional<OperatorCommand> operator_command() override;
  std::optional<VelocityLimits> velocity_limits() const override { return settings_.limits; }
  std::string describe_input(const std::string& input) const override;
  // The match picture and the vote while repeating, when /debug/enabled.
  StepObserver* observer() override;

 private:
  using Clock = std::chrono::steady_clock;
  struct Settings {
    CameraInfo camera;
    struct {
      std::string image, odometry, cmd_vel, operator_cmd_vel, teach_stop;  // "" = off
    } topics;
    bool debug = false;
    std::string debug_image, debug_vote;  // topics
    double operator_timeout = 0.0;
    double distance_deadband = 0.0;
    VelocityLimits limits;
  };
  static Settings read_settings(const nlohmann::json& values);

  struct Node;  // the roscpp handles, kept out of this header
  class DebugPublisher;
  Settings settings_;
  RosOdometryTracker odometry_;
  std::unique_ptr<Node> node_;
  std::unique_ptr<DebugPublisher> debug_;
  const Clock::time_point epoch_ = Clock::now();
  cv::Mat image_;
  double image_stamp_ = 0.0;
  bool odometry_heard_ = false;
  double odometry_stamp_ = 0.0;
  Velocity operator_velocity_;
  std::optional<Clock::time_point> operator_heard_;
  bool teach_stop_requested_ = false;
};

}  // namespace bearnav::ros1
