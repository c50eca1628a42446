#include "sim_backend.hpp"

#include <climits>
#include <cmath>

#include "bearnav/error.hpp"
#include "bearnav/params.hpp"

namespace bearnav::sim {

const char* const kDefaultParams = R"json({
  "path": "oval",
  "start_offset": {"x": 0.0, "y": 0.0, "theta": 0.0},
  "camera": {"width": 320, "height": 240, "hfov_deg": 45.0, "mount_height": 0.3},
  "limits": {"max_linear": 1.2, "max_angular": 2.0, "max_linear_accel": 1.0,
             "max_angular_accel": 3.0},
  "odometry": {"scale_error": 0.02, "distance_noise": 0.005, "heading_noise": 0.02,
               "slip": 0.02, "slip_noise": 0.03},
  "world": {"seed": 1, "objects_per_metre": 3.0, "min_distance": 2.0, "max_distance": 8.0,
            "clearance": 1.5, "texture_folder": ""},
  "appearance": {"brightness": 0.0, "contrast": 1.0, "noise": 0.0, "blur": 0.0, "night": false,
                 "moved_fraction": 0.0, "removed_fraction": 0.0},
  "noise_seed": 1,
  // Fault injection, seconds of robot time; null: never. From then on the odometry's stamp no
  // longer moves, the camera gives no new frame, or advance() throws.
  "faults": {"odometry_stops_at": null, "camera_stops_at": null, "throws_at": null}
})json";

namespace {

// Points within this many metres of each other when sampling the path for the world layout.
constexpr double kPathSampleStep = 0.1;

Params section(const Params& params, const std::string& key) {
  return Params(params.raw(key), "/" + key);
}

Camera read_camera(const Params& params) {
  const Params camera = section(params, "camera");
  return {camera.integer_in("width", 32, 4096), camera.integer_in("height", 32, 4096),
          camera.number_in("hfov_deg", 10.0, 170.0) * CV_PI / 180.0,
          camera.number_in("mount_height", 0.02, 10.0)};
}

ActuationLimits read_limits(const Params& params) {
  const Params limits = section(params, "limits");
  return {limits.positive_number("max_linear"), limits.positive_number("max_angular"),
          limits.positive_number("max_linear_accel"), limits.positive_number("max_angular_accel")};
}

MotionErrors read_errors(const Params& params) {
  const Params odometry = section(params, "odometry");
  MotionErrors errors;
  errors.slip = odometry.number_in("slip", 0.0, 0.9);
  errors.slip_noise = odometry.number_in("slip_noise", 0.0, 1.0);
  errors.scale_error = odometry.number_in("scale_error", -0.5, 0.5);
  errors.distance_noise = odometry.number_in("distance_noise", 0.0, 1.0);
  errors.heading_noise = odometry.number_in("heading_noise", 0.0, 1.0);
  return errors;
}

WorldLayout read_layout(const Params& params) {
  const Params world = section(params, "world");
  WorldLayout layout;
  layout.seed = static_cast<std::uint32_t>(world.integer_in("seed", 0, INT_MAX));
  layout.objects_per_metre = world.number_in("objects_per_metre", 0.1, 50.0);
  layout.min_distance = world.number_in("min_distance", 0.3, 100.0);
  layout.max_distance = world.number_in("max_distance", layout.min_distance, 200.0);
  layout.clearance = world.number_in("clearance", 0.0, layout.min_distance);
  layout.texture_folder = world.string("texture_folder");
  return layout;
}

double fault_time(const Params& faults, const std::string& key) {
  if (faults.raw(key).is_null()) return HUGE_VAL;
  return faults.number_in(key, 0.0, 1e9);
}

SimBackend::Faults read_faults(const Params& params) {
  const Params faults = section(params, "faults");
  return {fault_time(faults, "odometry_stops_at"), fault_time(faults, "camera_stops_at"),
          fault_time(faults, "throws_at")};
}

Pose2D read_start(const Params& params) {
  const Params offset = section(params, "start_offset");
  return {offset.number_in("x", -100.0, 100.0), offset.number_in("y", -100.0, 100.0),
          offset.number_in("theta", -2 * CV_PI, 2 * CV_PI)};
}

}  // namespace

SimBackend::SimBackend(const nlohmann::json& values)
    : path_(resolve_path(Params(values).raw("path"), "/path")),
      camera_(read_camera(Params(values))),
      operator_(path_.segments) {
  const Params params(values);
  const WorldLayout layout = read_layout(params);
  const Params look = section(params, "appearance");
  appearance_.brightness = look.number_in("brightness", -255.0, 255.0);
  appearance_.contrast = look.number_in("contrast", 0.0, 10.0);
  appearance_.noise = look.number_in("noise", 0.0, 128.0);
  appearance_.blur = look.number_in("blur", 0.0, 20.0);
  appearance_.night = look.boolean("night");
  const double moved = look.number_in("moved_fraction", 0.0, 1.0);
  const double removed = look.number_in("removed_fraction", 0.0, 1.0 - moved);
  const auto noise_seed = static_cast<std::uint64_t>(params.integer_in("noise_seed", 0, INT_MAX));

  const std::vector<Pose2D> samples = sample_path(path_.segments, kPathSampleStep);
  world_ = std::make_unique<World>(build_world(samples, layout));
  change_world(*world_, samples, layout, moved, removed);
  // Distinct streams, so that turning image noise on does not change the robot's motion.
  renderer_ = std::make_unique<Renderer>(*world_, camera_, appearance_, noise_seed * 2 + 1);
  limits_ = read_limits(params);
  faults_ = read_faults(params);
  robot_ = std::make_unique<DiffDrive>(read_start(params), limits_, read_errors(params),
                                       noise_seed * 2);
}

SimBackend::~SimBackend() { robot_->command({}); }

void SimBackend::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt))
    throw Error("sim robot: advance() needs a time step > 0 s, got " + std::to_string(dt));
  if (time_ >= faults_.throws_at)
    throw Error("sim robot: injected fault /faults/throws_at at " + std::to_string(time_) + " s");
  robot_->advance(dt);
  time_ += dt;
}

void SimBackend::command_velocity(const Velocity& velocity) {
  if (!std::isfinite(velocity.linear) || !std::isfinite(velocity.angular))
    throw Error("sim robot: refusing a non-finite velocity command");
  robot_->command(velocity);
}

std::optional<Odometry> SimBackend::odometry() {
  if (time_ < faults_.odometry_stops_at) {
    last_odometry_ = robot_->odometry();
    last_odometry_.stamp = time_;
  }
  return last_odometry_;
}

std::optional<VelocityLimits> SimBackend::velocity_limits() const {
  return VelocityLimits{limits_.max_linear, limits_.max_angular, limits_.max_linear_accel,
                        limits_.max_angular_accel};
}

CameraInfo SimBackend::camera_info() const {
  return {camera_.width, camera_.height, camera_.horizontal_fov};
}

CameraFrame SimBackend::camera_frame() {
  if (time_ >= faults_.camera_stops_at) return {last_frame_.image.clone(), last_frame_.stamp};
  const Pose2D& pose = robot_->ground_truth();
  if (!rendered_pose_ || rendered_pose_->x != pose.x || rendered_pose_->y != pose.y ||
      rendered_pose_->theta != pose.theta) {
    rendered_image_ = renderer_->render(pose);
    rendered_pose_ = pose;
  }
  last_frame_ = {rendered_image_, time_};
  return {rendered_image_.clone(), time_};
}

std::optional<OperatorCommand> SimBackend::operator_command() {
  return operator_.command(robot_->ground_truth());
}

}  // namespace bearnav::sim
