#pragma once
#include <cstdint>
#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/export.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/robot.hpp"

namespace bearnav {

// A taught map is one folder: manifest.json plus profile.bin and local_maps.bin (maps/FORMAT.md).
// Version 2 records each frontend plugin's version and full parameters; version 3 adds an index
// of the local map records (local_maps.idx) and learned.bin (what repeats learned, maps/FORMAT.md).
// Maps of versions 1 and 2 still load.
inline constexpr int kMapFormatVersion = 3;
inline constexpr int kOldestMapFormatVersion = 1;

// Profile values beyond these are refused when a map loads: no robot this framework drives is
// faster, and a corrupt or hand-edited value must not reach the motors.
inline constexpr double kMaxProfileLinear = 20.0;   // m/s
inline constexpr double kMaxProfileAngular = 20.0;  // rad/s

// The operator's velocities from `distance` on, until the next entry.
struct ProfileEntry {
  double distance = 0.0;
  double linear = 0.0;
  double angular = 0.0;
};

// The features seen at one place of the path, indexed by the travelled distance.
struct LocalMap {
  double distance = 0.0;
  Pose2D odometry_pose;
  // Where the robot really was, when the backend knew it; for evaluation, never for steering.
  std::optional<Pose2D> ground_truth;
  Features features;
  cv::Mat thumbnail;  // small 8-bit greyscale image for display; may be empty
};

enum class FeatureOrigin : std::uint8_t { Taught = 0, Learned = 1 };

// What repeats learned about one local map: the last committed record of learned.bin for it
// (maps/FORMAT.md "Version 3"), less the features, which are the local map's own.
struct LearnedState {
  std::uint32_t generation = 0;  // updates of this local map so far (1 for the first)
  // One per feature: inliers of confident votes raise it, visits where it failed lower it.
  std::vector<float> ratings;
  std::vector<FeatureOrigin> origins;
};

// What the map was made with. Repeating needs the same descriptor, so it is recorded exactly.
struct MapManifest {
  int format_version = kMapFormatVersion;
  std::string frontend;  // pipeline name, "orb" or "agast+brief"
  // {"name", "version", "params", "tunable"}: params complete (merged over the plugin's defaults)
  // since format version 2; version 1 recorded only {"name", "params"} as the user wrote them.
  nlohmann::json detector = nlohmann::json::object();
  nlohmann::json descriptor = nlohmann::json::object();
  DescriptorInfo descriptor_info;
  CameraInfo camera;
  nlohmann::json robot = nlohmann::json::object();  // {"name", "params"}
  double map_spacing = 0.2;
  double path_length = 0.0;
  std::string created;  // ISO 8601, UTC
  // False while teaching and after a teach that was killed: the map then holds what was
  // committed before, which is still a valid map.
  bool complete = false;
};

struct MapWriteOptions {
  // Each commit flushes the data to the disk before the manifest that makes it visible; tests and
  // benchmarks that do not need crash safety may turn it off.
  bool fsync = true;
};

// Writes a map incrementally. Records are appended to the data files; commit() makes everything
// added so far part of the map by replacing the manifest atomically (temp file, fsync, rename), so
// a process killed at any moment leaves the last committed map, never a corrupt one.
class BEARNAV_API MapWriter {
 public:
  // `directory` must not exist or be empty. Commits an empty map at once.
  MapWriter(const std::filesystem::path& directory, MapManifest manifest,
            MapWriteOptions options = {});
  ~MapWriter();
  MapWriter(const MapWriter&) = delete;
  MapWriter& operator=(const MapWriter&) = delete;

  void add_profile_entry(const ProfileEntry& entry);
  // Throws Error when the descriptors do not match the manifest's descriptor.
  void add_local_map(const LocalMap& local_map);
  void commit(double path_length);
  // The last commit; marks the map complete.
  void finish(double path_length);

  std::size_t profile_entries() const;
  std::size_t local_maps() const;
  const std::filesystem::path& directory() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class BEARNAV_API Map {
 public:
  // Checks the format version, the record sizes, every record's CRC32 and that the local map
  // index (format 3) describes the records; a problem is an Error naming the file and the field.
  // The local maps' descriptors (and thumbnails) are row views of one block per map, kept alive
  // by cv::Mat reference counting as long as any of them is.
  static Map load(const std::filesystem::path& directory);
  // What a repeat uses: reads the manifest, the profile and the local map index (format 3; older
  // maps: each local map record's frame and distance), and nothing else, so that opening and
  // holding a map of any length costs little.
  // Local maps are read when asked for and kept in a small cache around the last one asked for;
  // a background thread reads the first ones at once and, after prefetch(), those ahead. A record found corrupt when it is read is an
  // Error naming the file, the record and the field (Map::load would have refused the map).
  struct LazyOptions {
    std::size_t behind = 8;  // local maps kept before the last one asked for
    std::size_t ahead = 24;  // local maps kept, and prefetched, after it
  };
  static Map open(const std::filesystem::path& directory, LazyOptions options);
  static Map open(const std::filesystem::path& directory) { return open(directory, {}); }

  const MapManifest& manifest() const { return manifest_; }
  const std::vector<ProfileEntry>& profile() const { return profile_; }
  // All local maps; only for a map from load(): an opened map throws Error.
  const std::vector<LocalMap>& local_maps() const;
  std::size_t local_map_count() const { return distances_.size(); }
  // From an opened map, valid as long as it is held; from a loaded map, as long as the map lives.
  // Throws Error when an opened map's record turns out corrupt.
  std::shared_ptr<const LocalMap> local_map(std::size_t index) const;
  // Asks the background thread of an opened map to read the local maps from the one nearest
  // `distance` on and to drop those more than `behind` before it; returns at once (does nothing
  // on a loaded map).
  void prefetch(double distance) const;
  // Whether local_map(index) would return without reading the disk.
  bool in_memory(std::size_t index) const;
  double length() const { return manifest_.path_length; }
  // Where a repeat of the path ends, and on a closed path where its end meets its start: where
  // the operator stopped. A teach that ends with the operator's stop records the robot coasting
  // on past it, which a repeat coasts differently; without such a stop, length().
  double repeat_length() const;
  const std::filesystem::path& directory() const { return directory_; }

  // The entry in force at `distance`: the last one at or before it, else the first.
  const ProfileEntry& profile_at(double distance) const;
  // The heading change (rad, left positive) the profile makes from distance `from` to `to`
  // (from <= to): the integral of its curvature, angular / linear, over its entries.
  double turn_between(double from, double to) const;
  // Index of the local map whose distance is closest to `distance`.
  std::size_t nearest_local_map(double distance) const;
  // What repeats learned about local map `index`, read with the map (by load() and open()
  // alike); null where they learned nothing.
  const LearnedState* learned(std::size_t index) const;
  // Records learned.bin holds, superseded ones included: the updates repeats committed.
  std::size_t learned_record_count() const { return learned_records_; }

  // Throws Error, naming the map folder, when `pipeline` computes descriptors that cannot be
  // compared with the map's (another descriptor plugin, type, length or norm).
  void check_compatible(const FeaturePipeline& pipeline) const;
  // Throws Error naming the plugin, the parameter and both values when `current` (describe_map of
  // the repeat's config) runs another plugin version or differs in a parameter that is not
  // tunable, since the descriptors would then not mean the same.
  void check_same_frontend(const MapManifest& current) const;

 private:
  Map() = default;
  std::filesystem::path directory_;
  MapManifest manifest_;
  std::vector<ProfileEntry> profile_;
  std::vector<LocalMap> local_maps_;
  std::vector<double> distances_;  // of each local map, either way the map was read
  std::map<std::uint32_t, LearnedState> learned_;
  std::size_t learned_records_ = 0;
  struct Lazy;
  std::shared_ptr<Lazy> lazy_;  // set when opened lazily; shared by copies of the map
};

// What `bearnav map info` prints.
struct MapSummary {
  MapManifest manifest;
  std::size_t local_maps = 0;
  std::size_t profile_entries = 0;
  std::size_t min_features = 0;
  std::size_t max_features = 0;
  double mean_features = 0.0;
  std::uintmax_t bytes_on_disk = 0;
  // What repeats learned (learned.bin): records committed, local maps they changed, features
  // those hold that a repeat added, and the most updates any one local map had.
  std::size_t learned_records = 0;
  std::size_t learned_local_maps = 0;
  std::size_t learned_features = 0;
  std::size_t learned_generations = 0;
};
BEARNAV_API MapSummary summarise(const std::filesystem::path& directory);

BEARNAV_API std::string descriptor_type_name(int cv_type);
BEARNAV_API std::string norm_name(int cv_norm);

}  // namespace bearnav
