#include "bearnav/ros_messages.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "bearnav/error.hpp"

namespace bearnav {

double yaw_from_quaternion(double x, double y, double z, double w) {
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

void RosOdometryTracker::update(const Pose2D& pose, double stamp) {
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

cv::Mat decode_ros_image(const std::string& encoding, int width, int height, std::size_t step,
                         const std::uint8_t* data, std::size_t size, const CameraInfo& camera,
                         const std::string& what) {
  int channels = 0;
  if (encoding == "mono8") channels = 1;
  else if (encoding == "rgb8" || encoding == "bgr8") channels = 3;
  else
    throw Error(what + "encoding \"" + encoding +
                "\" is not supported; expected mono8, rgb8 or bgr8 (set the camera driver's "
                "output encoding)");
  if (width != camera.width || height != camera.height)
    throw Error(what + "frames are " + std::to_string(width) + "x" + std::to_string(height) +
                ", but robot params /camera say " + std::to_string(camera.width) + "x" +
                std::to_string(camera.height) + "; set camera.width and camera.height to the "
                "camera's resolution");
  const std::size_t row_bytes = static_cast<std::size_t>(width) * channels;
  const std::size_t needed = height > 0 ? step * (height - 1) + row_bytes : 0;
  if (step < row_bytes || size < needed)
    throw Error(what + encoding + " frame of " + std::to_string(width) + "x" +
                std::to_string(height) + " needs step >= " + std::to_string(row_bytes) + " and " +
                std::to_string(needed) + " data bytes, got step " + std::to_string(step) +
                " and " + std::to_string(size) + " bytes");
  const cv::Mat view(height, width, channels == 1 ? CV_8UC1 : CV_8UC3,
                     const_cast<std::uint8_t*>(data), step);
  if (encoding == "rgb8") {
    cv::Mat bgr;
    cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);
    return bgr;
  }
  return view.clone();
}

}  // namespace bearnav
