#pragma once
#include <functional>
#include <vector>

#include "bearnav/robot.hpp"

namespace bearnav::test {

// A unicycle without errors whose camera sees a panorama at infinity: the view depends on the
// heading only, so a heading error of theta shifts the scene by theta * focal length. Enough to
// check the engine's bookkeeping and the sign of its correction without the simulator.
class FakeRobot : public RobotBackend {
 public:
  struct Segment {
    double linear, angular, length;
  };
  FakeRobot(std::vector<Segment> path, Pose2D start = {});

  bool simulated() const override { return true; }
  double now() const override { return time_; }
  void advance(double dt) override;
  CameraInfo camera_info() const override { return {kWidth, kHeight, kFov}; }
  CameraFrame camera_frame() override;
  std::optional<Odometry> odometry() override { return Odometry{pose_, distance_, time_}; }
  void command_velocity(const Velocity& velocity) override { command_ = velocity; }
  std::optional<OperatorCommand> operator_command() override;
  std::optional<Pose2D> ground_truth() override { return pose_; }
  std::optional<VelocityLimits> velocity_limits() const override {
    return VelocityLimits{10.0, 10.0, 1000.0, 1000.0};
  }

  // Called after every advance(); tests use it to interrupt or kill a teach.
  std::function<void(int step)> after_step;
  const Velocity& last_command() const { return command_; }

  static constexpr int kWidth = 320;
  static constexpr int kHeight = 240;
  static constexpr double kFov = 0.8;

 private:
  std::vector<Segment> path_;
  cv::Mat panorama_;
  Pose2D pose_;
  Velocity command_;
  double distance_ = 0.0;
  double time_ = 0.0;
  int steps_ = 0;
};

}  // namespace bearnav::test
