#pragma once
#include <opencv2/core.hpp>

#include "bearnav/robot.hpp"

namespace bearnav::sim {

struct ActuationLimits {
  double max_linear = 1.2;         // m/s
  double max_angular = 2.0;        // rad/s
  double max_linear_accel = 1.0;   // m/s^2
  double max_angular_accel = 3.0;  // rad/s^2
};

// How the wheels' motion differs from the robot's real motion (slip) and from what the odometry
// reports. Noise is per square root of the wheel travel, so it does not depend on the control
// rate and vanishes when the robot stands still.
struct MotionErrors {
  double slip = 0.0;            // fraction of the wheel motion lost, linear and angular alike
  double slip_noise = 0.0;      // random slip: m and rad of real motion per sqrt(m) of wheel travel
  double scale_error = 0.0;     // odometry distance = wheel distance * (1 + scale_error)
  double distance_noise = 0.0;  // odometry distance noise, m per sqrt(m)
  double heading_noise = 0.0;   // odometry heading noise, rad per sqrt(m)
};

// A differential-drive robot: the real pose (ground truth) and the drifting odometry.
class DiffDrive {
 public:
  DiffDrive(const Pose2D& start, const ActuationLimits& limits, const MotionErrors& errors,
            std::uint64_t noise_seed);

  // Speeds beyond the limits are clipped; the velocity reaches the command at the acceleration
  // limits.
  void command(const Velocity& velocity);
  void advance(double dt);

  const Pose2D& ground_truth() const { return true_pose_; }
  const Odometry& odometry() const { return odometry_; }

 private:
  void ramp_velocity(double dt);

  ActuationLimits limits_;
  MotionErrors errors_;
  cv::RNG rng_;
  Velocity target_;
  Velocity velocity_;
  Pose2D true_pose_;
  Odometry odometry_;
};

}  // namespace bearnav::sim
