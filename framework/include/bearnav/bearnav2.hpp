#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/config.hpp"
#include "bearnav/map.hpp"
#include "bearnav/registry.hpp"

namespace bearnav {

// A route as BearNav2 saves it: one folder of `<distance>.jpg` images, `params` (YAML with
// `stepSize`, the metres between images) and `test.bag`, a ROS 1 bag whose bearnav2/DistancedTwist
// messages (geometry_msgs/Twist twist, float32 distance) are the operator's velocities.
struct Bearnav2Image {
  double distance = 0.0;
  std::filesystem::path file;
};

struct Bearnav2Route {
  std::vector<Bearnav2Image> images;  // by distance
  // From the bag: records sharing a distance collapsed to the last, commands of a standing robot
  // (all zero) left out, since a repeat drives through the teacher's pauses.
  std::vector<ProfileEntry> profile;
  std::size_t bag_records = 0;       // DistancedTwist messages in the bag
  double bag_end_distance = 0.0;     // the bag's last message
  std::optional<double> step_size;   // params: stepSize
  double length() const { return images.empty() ? 0.0 : images.back().distance; }
};

// Throws Error naming the file and what was expected.
BEARNAV_API Bearnav2Route read_bearnav2_route(const std::filesystem::path& folder);
// The velocity profile of a bag's bearnav2/DistancedTwist messages (any topic carrying them).
struct DistancedTwists {
  std::vector<ProfileEntry> profile;
  std::size_t records = 0;    // DistancedTwist messages
  double end_distance = 0.0;  // the last message's distance; the last entry holds past it
};
BEARNAV_API DistancedTwists read_distanced_twists(const std::filesystem::path& bag);

struct Bearnav2Import {
  Bearnav2Route route;
  std::size_t local_maps = 0;
  std::size_t profile_entries = 0;
};

// Writes a bearnav map of the route to `out` (which must not exist or be empty) through
// MapWriter, a local map per image with the config's frontend. The camera's horizontal field of
// view is `hfov_deg`, else the config's /robot/params/camera/hfov_deg; BearNav2 does not store it.
BEARNAV_API Bearnav2Import import_bearnav2_map(const std::filesystem::path& folder,
                                               const std::filesystem::path& out,
                                               const Config& config, const PluginRegistry& registry,
                                               std::optional<double> hfov_deg);

}  // namespace bearnav
