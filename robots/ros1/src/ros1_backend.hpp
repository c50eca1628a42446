#pragma once
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "bearnav/observer.hpp"
#include "bearnav/ros_robot.hpp"

namespace bearnav::ros1 {

// The plugin's parameters with every value present (the registry merges them over these).
const char* default_params();

// A live ROS 1 robot reached through roscpp, with the ros2 robot's topics and parameters. The
// master is ROS_MASTER_URI's. roscpp cannot initialise again after ros::shutdown, so a process has
// one ros1 backend at most; advance() runs the callbacks that arrived since the last call.
class Ros1Backend : public RosRobotBackend {
 public:
  explicit Ros1Backend(const nlohmann::json& params);
  // Sends a zero twist, so that the robot stops even when the engine could not.
  ~Ros1Backend() override;

  void advance(double dt) override;
  void command_velocity(const Velocity& velocity) override;
  std::string describe_input(const std::string& input) const override;
  // The match picture and the vote while repeating, when /debug/enabled.
  StepObserver* observer() override;

 private:
  struct Node;  // the roscpp handles, kept out of this header
  class DebugPublisher;
  std::unique_ptr<Node> node_;
  std::unique_ptr<DebugPublisher> debug_;
};

}  // namespace bearnav::ros1
