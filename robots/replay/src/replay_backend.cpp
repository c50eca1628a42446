#include "replay_backend.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "bearnav/bearnav2.hpp"
#include "bearnav/error.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/params.hpp"

namespace bearnav::replay {
namespace fs = std::filesystem;

const char* const kDefaultParams = R"json({
  "route": "",
  "hfov_deg": 0.0,
  "start_heading_offset": 0.0,
  "loop": true,
  "limits": {"max_linear": 2.0, "max_angular": 2.0, "max_linear_accel": 5.0,
             "max_angular_accel": 10.0}
})json";

ReplayBackend::ReplayBackend(const nlohmann::json& values) {
  const Params params(values);
  const fs::path route = params.string("route");
  if (route.empty())
    throw ParamError("/route", "expected a BearNav2 map folder or a bearnav map folder");
  route_name_ = route.string();
  const double hfov_deg = params.number_in("hfov_deg", 0.0, 179.0);
  heading_error_ = params.number_in("start_heading_offset", -M_PI, M_PI);
  loop_ = params.boolean("loop");
  const Params limits(params.raw("limits"), "/limits");
  limits_ = {limits.positive_number("max_linear"), limits.positive_number("max_angular"),
             limits.positive_number("max_linear_accel"),
             limits.positive_number("max_angular_accel")};

  if (fs::exists(route / "manifest.json")) {
    const Map map = Map::load(route);
    camera_ = map.manifest().camera;
    if (hfov_deg > 0) camera_.horizontal_fov_rad = hfov_deg * M_PI / 180.0;
    for (const LocalMap& local : map.local_maps()) {
      if (local.thumbnail.cols != camera_.width || local.thumbnail.rows != camera_.height)
        throw ParamError("/route", route_name_ + " keeps " + std::to_string(local.thumbnail.cols) +
                                       "x" + std::to_string(local.thumbnail.rows) +
                                       " thumbnails, not the camera's full " +
                                       std::to_string(camera_.width) + "x" +
                                       std::to_string(camera_.height) +
                                       " images; teach or import it with /map/thumbnail_width " +
                                       std::to_string(camera_.width));
      places_.push_back({local.distance, local.thumbnail});
    }
    profile_ = map.profile();
    length_ = map.length();
  } else {
    if (!(hfov_deg > 0))
      throw ParamError("/hfov_deg", "a BearNav2 route does not record the camera's field of "
                                    "view; expected degrees between 1 and 179");
    const Bearnav2Route recorded = read_bearnav2_route(route);
    for (const Bearnav2Image& image : recorded.images)
      places_.push_back({image.distance, read_gray_image(image.file)});
    profile_ = recorded.profile;
    length_ = recorded.length();
    camera_ = {places_.front().image.cols, places_.front().image.rows, hfov_deg * M_PI / 180.0};
  }
  if (places_.empty() || profile_.empty())
    throw ParamError("/route", route_name_ + " holds no images or no profile");
  route_distance_ = places_.front().distance;
}

ReplayBackend::~ReplayBackend() { command_ = {}; }

double ReplayBackend::curvature(double distance) const {
  auto entry = std::upper_bound(
      profile_.begin(), profile_.end(), distance,
      [](double d, const ProfileEntry& e) { return d < e.distance; });
  const ProfileEntry& in_force = entry == profile_.begin() ? profile_.front() : *(entry - 1);
  return std::abs(in_force.linear) > 1e-6 ? in_force.angular / in_force.linear : 0.0;
}

void ReplayBackend::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt))
    throw Error("replay robot: advance() needs a time step > 0 s, got " + std::to_string(dt));
  const double v = command_.linear, w = command_.angular;
  // The heading error grows by what the robot turns beyond the route's own turn over the step.
  heading_error_ = std::remainder(heading_error_ + (w - curvature(route_distance_) * v) * dt,
                                  2 * M_PI);
  route_distance_ += v * std::cos(heading_error_) * dt;
  if (loop_ && route_distance_ > length_) route_distance_ -= length_;
  route_distance_ = std::clamp(route_distance_, 0.0, length_);
  Pose2D& pose = odometry_.pose;
  pose.x += v * std::cos(pose.theta + w * dt / 2) * dt;
  pose.y += v * std::sin(pose.theta + w * dt / 2) * dt;
  pose.theta = std::remainder(pose.theta + w * dt, 2 * M_PI);
  odometry_.distance += std::abs(v) * dt;
  time_ += dt;
}

void ReplayBackend::command_velocity(const Velocity& velocity) {
  if (!std::isfinite(velocity.linear) || !std::isfinite(velocity.angular))
    throw Error("replay robot: refusing a non-finite velocity command");
  command_ = velocity;
}

std::optional<Odometry> ReplayBackend::odometry() {
  odometry_.stamp = time_;
  return odometry_;
}

std::optional<Pose2D> ReplayBackend::ground_truth() {
  return Pose2D{route_distance_, 0.0, heading_error_};
}

CameraFrame ReplayBackend::camera_frame() {
  const auto nearest = std::min_element(places_.begin(), places_.end(),
                                        [&](const Place& a, const Place& b) {
                                          return std::abs(a.distance - route_distance_) <
                                                 std::abs(b.distance - route_distance_);
                                        });
  // A camera turned left by e sees a point at bearing b at bearing b - e: it moves right by
  // f (tan b - tan(b - e)), f tan e at the image centre, with the focal length f from the FOV.
  const double focal = camera_.width / 2.0 / std::tan(camera_.horizontal_fov_rad / 2);
  const double shift = focal * std::tan(std::clamp(heading_error_, -1.5, 1.5));
  const cv::Mat translation = (cv::Mat_<double>(2, 3) << 1, 0, shift, 0, 1, 0);
  cv::Mat view;
  cv::warpAffine(nearest->image, view, translation, nearest->image.size(), cv::INTER_LINEAR,
                 cv::BORDER_CONSTANT, cv::Scalar(0));
  return {view, time_};
}

std::string ReplayBackend::describe_input(const std::string& input) const {
  if (input == "camera") return "camera (images replayed from " + route_name_ + ")";
  return input + " (replay robot)";
}

}  // namespace bearnav::replay
