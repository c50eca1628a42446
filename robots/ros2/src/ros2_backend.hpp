#pragma once
#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "bearnav/robot.hpp"
#include "bearnav/ros_messages.hpp"
#include "dds_participant.hpp"

namespace bearnav::ros2 {

// The plugin's parameters with every value present (the registry merges them over these).
extern const char* const kDefaultParams;

// A live ROS 2 robot reached over Cyclone DDS as rmw_cyclonedds would: subscribes to its camera,
// odometry and the operator's teleop twist, publishes velocity commands. Paced by the wall clock;
// advance() only drains what arrived since the last call.
class Ros2Backend : public RobotBackend {
 public:
  // `params`: complete, as merged over kDefaultParams; throws ParamError naming a bad key.
  explicit Ros2Backend(const nlohmann::json& params);

  // Sends a zero twist, so that the robot stops even when the engine could not.
  ~Ros2Backend() override;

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

 private:
  using Clock = std::chrono::steady_clock;

  // Every parameter, checked before a participant exists, so that a typo costs no network setup.
  struct Settings {
    int domain_id = 0;
    CameraInfo camera;
    struct {
      std::string image, odometry, cmd_vel, operator_cmd_vel, teach_stop;  // DDS names, "" = off
    } topics;
    bool reliable_images = false;
    double operator_timeout = 0.0;
    double distance_deadband = 0.0;
    VelocityLimits limits;
  };
  static Settings read_settings(const nlohmann::json& values);
  // Throws Error naming the topic and the policy when a peer's QoS cannot match an endpoint's.
  void check_qos(dds_entity_t endpoint, const std::string& topic, bool reader) const;

  Settings settings_;
  RosOdometryTracker odometry_;
  DdsParticipant participant_;
  dds_entity_t image_reader_;
  dds_entity_t odometry_reader_;
  dds_entity_t cmd_vel_writer_;
  dds_entity_t operator_reader_ = 0;  // 0 while the topic is off
  dds_entity_t teach_stop_reader_ = 0;

  const Clock::time_point epoch_ = Clock::now();
  cv::Mat image_;
  double image_stamp_ = 0.0;
  bool odometry_heard_ = false;
  double odometry_stamp_ = 0.0;
  Velocity operator_velocity_;
  std::optional<Clock::time_point> operator_heard_;
  bool teach_stop_requested_ = false;
};

}  // namespace bearnav::ros2
