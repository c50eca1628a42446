#pragma once
#include "bearnav/robot.hpp"

namespace bearnav::ros2 {

// Yaw (rad, counter-clockwise about z) of a unit quaternion.
double yaw_from_quaternion(double x, double y, double z, double w);

// Turns the robot's odometry poses into bearnav odometry. The travelled distance grows only when
// the position has moved more than `deadband` metres from where distance was last counted, so the
// jitter of a standing robot's odometry never adds up, while slow motion still counts in full
// once it leaves the deadband.
class OdometryTracker {
 public:
  explicit OdometryTracker(double deadband) : deadband_(deadband) {}

  void update(const Pose2D& pose, double stamp);
  const Odometry& current() const { return current_; }

 private:
  double deadband_;
  bool started_ = false;
  double counted_x_ = 0.0;  // where the distance was last counted
  double counted_y_ = 0.0;
  Odometry current_;
};

}  // namespace bearnav::ros2
