#pragma once
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "bearnav/export.hpp"
#include "bearnav/robot.hpp"

namespace bearnav {

// What every ROS robot backend (ROS 1 or ROS 2, whatever the transport) does with the messages.

// Yaw (rad, counter-clockwise about z) of a unit quaternion.
BEARNAV_API double yaw_from_quaternion(double x, double y, double z, double w);

// Turns the robot's odometry poses into bearnav odometry. The travelled distance grows only when
// the position has moved more than `deadband` metres from where distance was last counted, so the
// jitter of a standing robot's odometry never adds up, while slow motion still counts in full
// once it leaves the deadband.
class BEARNAV_API RosOdometryTracker {
 public:
  explicit RosOdometryTracker(double deadband) : deadband_(deadband) {}
  void update(const Pose2D& pose, double stamp);
  const Odometry& current() const { return current_; }

 private:
  double deadband_;
  bool started_ = false;
  double counted_x_ = 0.0;
  double counted_y_ = 0.0;
  Odometry current_;
};

// The fields of a sensor_msgs/Image (mono8, rgb8 or bgr8) as an 8-bit greyscale or BGR matrix
// that owns its pixels. Throws Error starting with `what` when the frame does not have the
// camera's size, has another encoding, or carries fewer bytes than its step and height promise.
BEARNAV_API cv::Mat decode_ros_image(const std::string& encoding, int width, int height,
                                     std::size_t step, const std::uint8_t* data,
                                     std::size_t size, const CameraInfo& camera,
                                     const std::string& what);

}  // namespace bearnav
