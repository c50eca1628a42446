#pragma once
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "bearnav/ros_robot.hpp"
#include "dds_participant.hpp"

namespace bearnav::ros2 {

// The plugin's parameters with every value present (the registry merges them over these).
const char* default_params();

// A live ROS 2 robot reached over Cyclone DDS as rmw_cyclonedds would: subscribes to its camera,
// odometry and the operator's teleop twist, publishes velocity commands. Paced by the wall clock;
// advance() only drains what arrived since the last call.
class Ros2Backend : public RosRobotBackend {
 public:
  // `params`: complete, as merged over default_params(); throws ParamError naming a bad key.
  explicit Ros2Backend(const nlohmann::json& params);

  // Sends a zero twist, so that the robot stops even when the engine could not.
  ~Ros2Backend() override;

  void advance(double dt) override;
  void command_velocity(const Velocity& velocity) override;
  std::string describe_input(const std::string& input) const override;
  // The match picture and the vote while repeating, when /debug/enabled.
  StepObserver* observer() override;

 private:
  // The DDS-only parameters, checked before a participant exists, so that a typo costs no
  // network setup.
  struct DdsSettings {
    int domain_id = 0;
    bool reliable_images = false;
  };
  static DdsSettings read_dds_settings(const nlohmann::json& values);
  // Throws Error naming the topic and the policy when a peer's QoS cannot match an endpoint's.
  void check_qos(dds_entity_t endpoint, const std::string& topic, bool reader) const;

  class DebugPublisher;
  DdsSettings dds_settings_;
  DdsParticipant participant_;
  dds_entity_t image_reader_;
  dds_entity_t odometry_reader_;
  dds_entity_t cmd_vel_writer_;
  dds_entity_t operator_reader_ = 0;  // 0 while the topic is off
  dds_entity_t teach_stop_reader_ = 0;
  std::unique_ptr<DebugPublisher> debug_;
};

}  // namespace bearnav::ros2
