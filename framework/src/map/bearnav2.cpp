#include "bearnav/bearnav2.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "bearnav/engine.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/rosbag.hpp"

namespace bearnav {
namespace fs = std::filesystem;
namespace {

constexpr char kDistancedTwist[] = "bearnav2/DistancedTwist";
// geometry_msgs/Twist (two Vector3 of float64) and a float32.
constexpr std::size_t kDistancedTwistSize = 6 * 8 + 4;

// The number a file stem spells in full ("12.468949317932129"), or nullopt.
std::optional<double> parse_distance(const std::string& text) {
  std::istringstream in(text);
  in.imbue(std::locale::classic());
  double value = 0.0;
  if (!(in >> value) || !in.eof() || !std::isfinite(value) || value < 0.0) return std::nullopt;
  return value;
}

std::optional<double> read_step_size(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos || line.compare(0, colon, "stepSize") != 0) continue;
    std::string value = line.substr(colon + 1);
    value.erase(0, value.find_first_not_of(" \t"));
    value.erase(value.find_last_not_of(" \t\r") + 1);
    const std::optional<double> step = parse_distance(value);
    if (!step || *step <= 0.0)
      throw Error(file.string() + ": stepSize: expected a positive number of metres, got '" +
                  value + "'");
    return step;
  }
  return std::nullopt;
}

// The definition's fields without comments and the definitions of the nested types.
std::string top_level_fields(const std::string& definition) {
  std::istringstream in(definition);
  std::string line, fields;
  while (std::getline(in, line)) {
    if (line.rfind("===", 0) == 0) break;
    line = line.substr(0, line.find('#'));
    std::istringstream words(line);
    std::string type, name;
    if (words >> type >> name) fields += type + " " + name + ";";
  }
  return fields;
}

Pose2D advance_pose(Pose2D pose, const ProfileEntry& entry, double ds) {
  // The turn the profile commands over ds metres: the angular rate per metre travelled.
  const double turn = std::abs(entry.linear) > 1e-6 ? entry.angular / entry.linear * ds : 0.0;
  const double mid = pose.theta + turn / 2;
  pose.x += ds * std::cos(mid);
  pose.y += ds * std::sin(mid);
  pose.theta = std::remainder(pose.theta + turn, 2 * M_PI);
  return pose;
}

double hfov_from_config(const Config& config) {
  const nlohmann::json& robot = config.json().at("robot");
  const nlohmann::json* camera = nullptr;
  if (robot.contains("params") && robot["params"].contains("camera"))
    camera = &robot["params"]["camera"];
  if (!camera || !camera->contains("hfov_deg"))
    throw Error(config.origin() + ": /robot/params/camera/hfov_deg: missing, and no --hfov-deg " +
                "given; BearNav2 maps do not record the camera's horizontal field of view");
  const nlohmann::json& value = (*camera)["hfov_deg"];
  if (!value.is_number())
    throw Error(config.origin() + ": /robot/params/camera/hfov_deg: expected a number of degrees");
  return value.get<double>();
}

}  // namespace

DistancedTwists read_distanced_twists(const fs::path& bag_file) {
  const rosbag::Bag bag = rosbag::read_bag(bag_file);
  std::vector<std::uint32_t> ids;
  for (const rosbag::Connection& c : bag.connections) {
    if (c.type != kDistancedTwist) continue;
    if (top_level_fields(c.message_definition) != "geometry_msgs/Twist twist;float32 distance;")
      throw Error(bag_file.string() + ": topic " + c.topic + ": " + kDistancedTwist +
                  " defined as '" + top_level_fields(c.message_definition) +
                  "', expected 'geometry_msgs/Twist twist; float32 distance'");
    ids.push_back(c.id);
  }
  if (ids.empty())
    throw Error(bag_file.string() + ": no topic of type " + kDistancedTwist +
                " (BearNav2's recorded_actions)");
  std::vector<ProfileEntry> profile;
  std::size_t count = 0;
  double end_distance = 0.0;
  for (const rosbag::Message& m : bag.messages) {
    if (std::find(ids.begin(), ids.end(), m.connection) == ids.end()) continue;
    const std::string what = bag_file.string() + ": " + kDistancedTwist + " message " +
                             std::to_string(count);
    if (m.data.size() != kDistancedTwistSize)
      throw Error(what + ": " + std::to_string(m.data.size()) + " bytes, expected " +
                  std::to_string(kDistancedTwistSize));
    rosbag::MessageReader in(m.data, what);
    ProfileEntry entry;
    entry.linear = in.float64();
    in.float64();  // linear.y, linear.z: a ground robot drives forward only
    in.float64();
    in.float64();  // angular.x, angular.y
    in.float64();
    entry.angular = in.float64();
    entry.distance = in.float32();
    ++count;
    end_distance = entry.distance;
    if (!std::isfinite(entry.distance) || !std::isfinite(entry.linear) ||
        !std::isfinite(entry.angular) || std::abs(entry.linear) > kMaxProfileLinear ||
        std::abs(entry.angular) > kMaxProfileAngular)
      throw Error(what + ": distance " + std::to_string(entry.distance) + " m, linear " +
                  std::to_string(entry.linear) + " m/s, angular " + std::to_string(entry.angular) +
                  " rad/s; expected finite values within " + std::to_string(kMaxProfileLinear) +
                  " m/s and " + std::to_string(kMaxProfileAngular) + " rad/s");
    if (!profile.empty() && entry.distance < profile.back().distance)
      throw Error(what + ": distance " + std::to_string(entry.distance) + " m after " +
                  std::to_string(profile.back().distance) + " m; expected never decreasing");
    if (entry.linear == 0.0 && entry.angular == 0.0) continue;
    if (!profile.empty() && profile.back().distance == entry.distance)
      profile.back() = entry;
    else
      profile.push_back(entry);
  }
  if (profile.empty())
    throw Error(bag_file.string() + ": no " + kDistancedTwist + " message moves the robot (" +
                std::to_string(count) + " messages, all zero)");
  // Entries repeating the one before add nothing: the last one holds until the next.
  DistancedTwists result;
  for (const ProfileEntry& e : profile)
    if (result.profile.empty() || result.profile.back().linear != e.linear ||
        result.profile.back().angular != e.angular)
      result.profile.push_back(e);
  result.records = count;
  result.end_distance = end_distance;
  return result;
}

Bearnav2Route read_bearnav2_route(const fs::path& folder) {
  if (!fs::is_directory(folder))
    throw Error(folder.string() + ": not a folder (expected a BearNav2 map folder)");
  Bearnav2Route route;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".jpg") continue;
    const std::optional<double> distance = parse_distance(entry.path().stem().string());
    if (!distance)
      throw Error(entry.path().string() + ": expected an image named by its travelled distance " +
                  "in metres (as BearNav2 saves them, e.g. 12.468949317932129.jpg)");
    route.images.push_back({*distance, entry.path()});
  }
  if (route.images.empty())
    throw Error(folder.string() + ": no <distance>.jpg images (expected a BearNav2 map folder)");
  std::sort(route.images.begin(), route.images.end(),
            [](const Bearnav2Image& a, const Bearnav2Image& b) { return a.distance < b.distance; });
  route.step_size = read_step_size(folder / "params");
  const fs::path bag = folder / "test.bag";
  if (!fs::exists(bag))
    throw Error(bag.string() + ": missing (BearNav2 records the taught velocities there)");
  DistancedTwists twists = read_distanced_twists(bag);
  route.profile = std::move(twists.profile);
  route.bag_records = twists.records;
  route.bag_end_distance = twists.end_distance;
  return route;
}

Bearnav2Import import_bearnav2_map(const fs::path& folder, const fs::path& out,
                                   const Config& config, const PluginRegistry& registry,
                                   std::optional<double> hfov_deg) {
  Bearnav2Import result;
  result.route = read_bearnav2_route(folder);
  const Bearnav2Route& route = result.route;
  const double fov_deg = hfov_deg ? *hfov_deg : hfov_from_config(config);
  if (!(fov_deg > 1.0 && fov_deg < 179.0))
    throw Error((hfov_deg ? std::string("--hfov-deg") : config.origin() +
                 ": /robot/params/camera/hfov_deg") +
                ": expected a horizontal field of view between 1 and 179 degrees, got " +
                std::to_string(fov_deg));

  const cv::Mat first = read_gray_image(route.images.front().file);
  CameraInfo camera{first.cols, first.rows, fov_deg * M_PI / 180.0};
  TeachSettings settings = teach_settings(config);
  if (route.step_size) settings.map_spacing = *route.step_size;
  const std::shared_ptr<FeaturePipeline> pipeline = make_pipeline(config, registry);
  MapManifest manifest = describe_map(config, registry, *pipeline, camera, settings);
  manifest.robot = {{"name", "bearnav2-import"},
                    {"params", {{"folder", fs::absolute(folder).lexically_normal().string()}}}};

  MapWriter writer(out, manifest, settings.write);
  for (const ProfileEntry& entry : route.profile) writer.add_profile_entry(entry);
  // BearNav2 keeps no poses; the profile integrated over distance stands in for odometry.
  Pose2D pose;
  double pose_distance = 0.0;
  for (const Bearnav2Image& image : route.images) {
    const cv::Mat gray = image.file == route.images.front().file ? first
                                                                 : read_gray_image(image.file);
    if (gray.size() != first.size())
      throw Error(image.file.string() + ": " + std::to_string(gray.cols) + "x" +
                  std::to_string(gray.rows) + " image; the route's first image is " +
                  std::to_string(first.cols) + "x" + std::to_string(first.rows));
    for (std::size_t i = 0; i < route.profile.size() && pose_distance < image.distance; ++i) {
      const double next = i + 1 < route.profile.size() ? route.profile[i + 1].distance : INFINITY;
      if (next <= pose_distance) continue;
      const double until = std::min(next, image.distance);
      pose = advance_pose(pose, route.profile[i], until - pose_distance);
      pose_distance = until;
    }
    LocalMap local_map;
    local_map.distance = image.distance;
    local_map.odometry_pose = pose;
    local_map.features = pipeline->extract(gray);
    local_map.thumbnail = make_thumbnail(gray, settings.thumbnail_width);
    writer.add_local_map(local_map);
    writer.commit(image.distance);
  }
  writer.finish(route.length());
  result.local_maps = writer.local_maps();
  result.profile_entries = writer.profile_entries();
  return result;
}

}  // namespace bearnav
