#pragma once
#include <cmath>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/plugin.hpp"

namespace bearnav {

struct Pose2D {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

// The pose a fraction t of the way from a to b. The heading turns the short way round from a's
// as given, so an unwrapped heading (the sim's ground truth) stays unwrapped.
inline Pose2D pose_between(const Pose2D& a, const Pose2D& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y),
          a.theta + t * std::remainder(b.theta - a.theta, 2.0 * CV_PI)};
}

struct Odometry {
  Pose2D pose;             // in the odometry frame, drifts
  double distance = 0.0;   // travelled distance along the path, metres, never decreasing
  double stamp = 0.0;      // when it was received, seconds on the backend's clock (now())
};

struct CameraFrame {
  cv::Mat image;       // 8-bit greyscale or BGR; empty when no frame has arrived yet
  double stamp = 0.0;  // when it was received, seconds on the backend's clock (now())
};

// What the robot can do; commands beyond it are clamped by the engine before they go out.
struct VelocityLimits {
  double max_linear = 0.0;         // m/s, forward or backward
  double max_angular = 0.0;        // rad/s
  double max_linear_accel = 0.0;   // m/s^2
  double max_angular_accel = 0.0;  // rad/s^2
};

struct Velocity {
  double linear = 0.0;   // m/s
  double angular = 0.0;  // rad/s, positive counter-clockwise
};

struct CameraInfo {
  int width = 0;
  int height = 0;
  double horizontal_fov_rad = 0.0;
};

// What the operator asks for while teaching.
struct OperatorCommand {
  Velocity velocity;
  bool finished = false;  // the operator ended the teach
};

class StepObserver;

// A robot: a simulator, a replay of recorded data, or a live robot over a transport. The runtime
// owns time, the loop and safety (Nav2's split): it calls advance() once per control period, reads
// sensors and writes commands, watches the sensors' stamps and stops the robot on every exit path,
// so a backend needs no threads or timers of its own and only reports what it received and when.
// The engine serialises all calls; command_velocity() may come from another thread than the rest.
// Every backend stops its robot when it is destroyed.
class BEARNAV_API RobotBackend : public Plugin {
 public:
  ~RobotBackend() override;

  // A simulated backend runs as fast as the runtime asks; a live one is paced by the wall clock.
  virtual bool simulated() const = 0;
  // The backend's clock in seconds: a simulator's robot time, a live backend's steady clock. The
  // stamps of odometry and camera frames are on it, so the engine can tell their age.
  virtual double now() const = 0;
  // Move time forward by dt seconds: a simulator integrates, a live backend polls its transport.
  virtual void advance(double dt) = 0;

  virtual CameraInfo camera_info() const = 0;
  // The latest camera frame and when it arrived; an empty image when none has arrived yet.
  virtual CameraFrame camera_frame() = 0;
  // The latest odometry; nullopt until the first message has arrived.
  virtual std::optional<Odometry> odometry() = 0;
  virtual void command_velocity(const Velocity& velocity) = 0;
  // During teaching: what the operator commands now; nullopt when the backend has no operator.
  virtual std::optional<OperatorCommand> operator_command() = 0;
  // Evaluation only, where the backend knows it (a simulator); the engine never steers by it.
  virtual std::optional<Pose2D> ground_truth() { return std::nullopt; }

  // The robot's limits where its config states them; repeat settings default to these.
  virtual std::optional<VelocityLimits> velocity_limits() const { return std::nullopt; }
  // Where each input comes from, for "waiting for ..." and "... went silent" messages: one line
  // per input, keyed "odometry", "camera", "operator" (a live backend: topic names and QoS).
  virtual std::string describe_input(const std::string& input) const { return input; }
  // Debug output the backend publishes itself while repeating (ROS topics); nullptr for none.
  virtual StepObserver* observer() { return nullptr; }
};

}  // namespace bearnav
