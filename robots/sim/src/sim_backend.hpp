#pragma once
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>

#include "bearnav/robot.hpp"
#include "kinematics.hpp"
#include "path_script.hpp"
#include "renderer.hpp"
#include "world.hpp"

namespace bearnav::sim {

// The plugin's parameters with every value present (the registry merges them over these).
extern const char* const kDefaultParams;

// A simulated robot in a rendered world built around the taught path. Teach and repeat are
// separate runs with the same path and world seed; the appearance parameters say how the world
// looks in this run.
class SimBackend : public RobotBackend {
 public:
  // `params`: complete, as merged over kDefaultParams; throws ParamError naming a bad key.
  explicit SimBackend(const nlohmann::json& params);

  ~SimBackend() override;

  bool simulated() const override { return true; }
  double now() const override { return time_; }
  void advance(double dt) override;
  CameraInfo camera_info() const override;
  CameraFrame camera_frame() override;
  std::optional<Odometry> odometry() override;
  void command_velocity(const Velocity& velocity) override;
  std::optional<OperatorCommand> operator_command() override;
  std::optional<Pose2D> ground_truth() override { return robot_->ground_truth(); }
  std::optional<VelocityLimits> velocity_limits() const override;

  const PathScript& path() const { return path_; }
  const World& world() const { return *world_; }
  const Camera& camera() const { return camera_; }
  const Appearance& appearance() const { return appearance_; }

  // Seconds of robot time after which a sensor goes silent or advance() throws, so that the
  // engine's safety guarantees can be tested without a network; infinite when not configured.
  struct Faults {
    double odometry_stops_at = HUGE_VAL;
    double camera_stops_at = HUGE_VAL;
    double throws_at = HUGE_VAL;
  };

 private:
  PathScript path_;
  Camera camera_;
  Appearance appearance_;
  std::unique_ptr<World> world_;  // the renderer refers to it, so it never moves
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<DiffDrive> robot_;
  ScriptedOperator operator_;
  ActuationLimits limits_;
  Faults faults_;
  double time_ = 0.0;
  std::optional<Pose2D> rendered_pose_;
  cv::Mat rendered_image_;
  CameraFrame last_frame_;
  Odometry last_odometry_;
};

}  // namespace bearnav::sim
