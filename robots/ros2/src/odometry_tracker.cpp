#include "odometry_tracker.hpp"

#include <cmath>

namespace bearnav::ros2 {

double yaw_from_quaternion(double x, double y, double z, double w) {
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

void OdometryTracker::update(const Pose2D& pose, double stamp) {
  if (!started_) {
    counted_x_ = pose.x;
    counted_y_ = pose.y;
    started_ = true;
  }
  const double moved = std::hypot(pose.x - counted_x_, pose.y - counted_y_);
  if (moved > deadband_) {
    current_.distance += moved;
    counted_x_ = pose.x;
    counted_y_ = pose.y;
  }
  current_.pose = pose;
  current_.stamp = stamp;
}

}  // namespace bearnav::ros2
