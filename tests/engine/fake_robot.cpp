#include "fake_robot.hpp"

#include <algorithm>
#include <cmath>

#include "bearnav/synthetic.hpp"

namespace bearnav::test {

FakeRobot::FakeRobot(std::vector<Segment> path, Pose2D start)
    : path_(std::move(path)), panorama_(procedural_texture({4 * kWidth, kHeight}, 5)), pose_(start) {}

void FakeRobot::advance(double dt) {
  pose_.x += command_.linear * dt * std::cos(pose_.theta);
  pose_.y += command_.linear * dt * std::sin(pose_.theta);
  pose_.theta += command_.angular * dt;
  distance_ += std::abs(command_.linear) * dt;
  time_ += dt;
  if (after_step) after_step(++steps_);
}

CameraFrame FakeRobot::camera_frame() {
  // Turning left (theta > 0) moves the scene to the right in the image.
  const double focal = kWidth / kFov;
  // Beyond the panorama's 3.2 rad the view stops turning, which no test relies on.
  const int left = std::clamp(static_cast<int>(std::lround(1.5 * kWidth - pose_.theta * focal)), 0,
                              panorama_.cols - kWidth);
  return {panorama_(cv::Rect(left, 0, kWidth, kHeight)).clone(), time_};
}

std::optional<OperatorCommand> FakeRobot::operator_command() {
  double end = 0.0;
  for (const Segment& segment : path_) {
    end += segment.length;
    if (distance_ < end - 1e-9) return OperatorCommand{{segment.linear, segment.angular}, false};
  }
  return OperatorCommand{{}, true};
}

}  // namespace bearnav::test
