#pragma once
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "bearnav/plugin.hpp"

namespace bearnav {

struct Pose2D {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

struct Odometry {
  Pose2D pose;             // in the odometry frame, drifts
  double distance = 0.0;   // travelled distance along the path, metres, never decreasing
  double stamp = 0.0;      // seconds, backend's clock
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

// A robot: a simulator, a replay of recorded data, or a live robot over a transport. The runtime
// owns time and the loop: it calls advance() once per control period and then reads sensors and
// writes commands, so a backend needs no threads or timers of its own.
class BEARNAV_API RobotBackend : public Plugin {
 public:
  ~RobotBackend() override;

  // A simulated backend runs as fast as the runtime asks; a live one is paced by the wall clock.
  virtual bool simulated() const = 0;
  // Move time forward by dt seconds: a simulator integrates, a live backend polls its transport.
  virtual void advance(double dt) = 0;

  virtual CameraInfo camera_info() const = 0;
  // The latest camera frame, 8-bit greyscale or BGR; empty when none has arrived yet.
  virtual cv::Mat camera_image() = 0;
  virtual Odometry odometry() = 0;
  virtual void command_velocity(const Velocity& velocity) = 0;
  // During teaching: what the operator commands now; nullopt when the backend has no operator.
  virtual std::optional<OperatorCommand> operator_command() = 0;
  // Evaluation only, where the backend knows it (a simulator); the engine never steers by it.
  virtual std::optional<Pose2D> ground_truth() { return std::nullopt; }
};

}  // namespace bearnav
