#pragma once
#include <nlohmann/json.hpp>
#include <vector>

#include "bearnav/map.hpp"
#include "bearnav/robot.hpp"

namespace bearnav::replay {

extern const char* const kDefaultParams;

// A simulated unicycle on a route recorded as images by distance. Its state is the distance along
// the route and the heading error against the route; the camera serves the recorded image nearest
// that distance, shifted horizontally as a pure rotation by the heading error would shift it. The
// route's own turning is the recorded profile's (angular / linear per metre), so a command equal
// to the profile keeps the heading error constant and only the visual correction changes it.
// Lateral offset and parallax are not modelled.
class ReplayBackend : public RobotBackend {
 public:
  explicit ReplayBackend(const nlohmann::json& params);
  ~ReplayBackend() override;

  bool simulated() const override { return true; }
  double now() const override { return time_; }
  void advance(double dt) override;
  CameraInfo camera_info() const override { return camera_; }
  CameraFrame camera_frame() override;
  std::optional<Odometry> odometry() override;
  void command_velocity(const Velocity& velocity) override;
  std::optional<OperatorCommand> operator_command() override { return std::nullopt; }
  // x: distance along the route, y: 0 (lateral offset is not modelled), theta: heading error
  // against the route at that distance (positive: turned left).
  std::optional<Pose2D> ground_truth() override;
  std::optional<VelocityLimits> velocity_limits() const override { return limits_; }
  std::string describe_input(const std::string& input) const override;

 private:
  struct Place {
    double distance = 0.0;
    cv::Mat image;
  };
  // The route's turn per metre at `distance`.
  double curvature(double distance) const;

  std::string route_name_;
  std::vector<Place> places_;
  std::vector<ProfileEntry> profile_;
  double length_ = 0.0;
  bool loop_ = true;
  CameraInfo camera_;
  VelocityLimits limits_;
  double time_ = 0.0;
  double route_distance_ = 0.0;
  double heading_error_ = 0.0;
  Odometry odometry_;
  Velocity command_;
};

}  // namespace bearnav::replay
