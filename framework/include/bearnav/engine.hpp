#pragma once
#include <atomic>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/config.hpp"
#include "bearnav/map.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/robot.hpp"

namespace bearnav {

// The teach-and-repeat engine of the paper: teaching records the operator's velocities by
// travelled distance (the path profile) and a local map of image features every map_spacing
// metres; repeating replays the profile and corrects only the heading from the image shift.

struct TeachSettings {
  double map_spacing = 0.2;     // metres of odometric distance between local maps
  double control_period = 0.1;  // seconds per loop step
  double max_duration = 3600;   // seconds of robot time; ends a teach whose operator never stops
  int thumbnail_width = 64;     // pixels; 0 stores no thumbnails
  MapWriteOptions write;
};

enum class RepeatMode {
  ProfileAndVision,  // the paper's method
  ProfileOnly,       // ablation: no visual correction
  VisionOnly,        // ablation: constant forward speed, heading from vision alone
};
BEARNAV_API RepeatMode parse_repeat_mode(const std::string& text);  // throws Error
BEARNAV_API std::string to_string(RepeatMode mode);

struct RepeatSettings {
  RepeatMode mode = RepeatMode::ProfileAndVision;
  // rad/s of steering per radian of bearing error, so it does not depend on the image width.
  double gain = 1.0;
  double max_correction = 1.0;  // rad/s, the largest visual correction added to the profile
  int traversals = 1;           // loops of the path, each starting where the last one ended
  double control_period = 0.1;  // seconds per loop step
  double vision_only_speed = 0.3;  // m/s in VisionOnly mode
  // Seconds of robot time without progress along the path after which the repeat gives up
  // (a profile that stops the robot, a robot held by an obstacle).
  double stall_timeout = 30.0;
};

// Reads the "teach", "repeat" and "map" sections; errors name the config file and pointer.
BEARNAV_API TeachSettings teach_settings(const Config& config);
BEARNAV_API RepeatSettings repeat_settings(const Config& config);

// The robot backend named by the config's "robot" section.
BEARNAV_API std::shared_ptr<RobotBackend> make_robot(const Config& config,
                                                     const PluginRegistry& registry);

// What a new map records about how it was made.
BEARNAV_API MapManifest describe_map(const Config& config, const FeaturePipeline& pipeline,
                                     const RobotBackend& robot, const TeachSettings& settings);

struct TeachResult {
  double path_length = 0.0;
  double duration = 0.0;  // seconds of robot time
  std::size_t profile_entries = 0;
  std::size_t local_maps = 0;
  bool interrupted = false;  // stopped by the stop flag rather than by the operator
  bool timed_out = false;    // stopped by max_duration
};

// Drives the robot by its operator until the operator finishes, `stop` becomes true, or
// max_duration passes, committing the map after every local map so that a teach killed at any
// point leaves a loadable map. Throws Error when the backend has no operator.
BEARNAV_API TeachResult teach(RobotBackend& robot, const FeaturePipeline& pipeline,
                              MapWriter& writer, const TeachSettings& settings,
                              const std::atomic<bool>* stop = nullptr);

// One control step of a repeat.
struct TelemetryRecord {
  double time = 0.0;      // seconds since the repeat started
  int traversal = 0;      // 0-based loop number
  double distance = 0.0;  // odometric distance along the path in this traversal
  std::size_t map_index = 0;
  int features = 0;  // in the current view
  int matches = 0;
  int votes = 0;  // matches that agree with the winning shift
  bool conclusive = false;
  double shift_px = 0.0;
  double bearing_rad = 0.0;  // heading error seen by the camera, positive: turn left to fix
  double correction = 0.0;   // rad/s added to the profile's angular velocity
  Velocity command;
  Pose2D odometry;
  std::optional<Pose2D> ground_truth;
};

// Where a traversal ended: the robot state when its distance reached the path length.
struct LoopEnd {
  int traversal = 0;
  double time = 0.0;
  Pose2D odometry;
  std::optional<Pose2D> ground_truth;
};

struct RepeatResult {
  std::vector<LoopEnd> loops;
  double duration = 0.0;
  bool interrupted = false;
  bool stalled = false;
};

using TelemetryCallback = std::function<void(const TelemetryRecord&)>;

// Repeats the map's path `traversals` times from where the robot stands, taken as the path start.
// Throws Error when the pipeline's descriptor differs from the map's.
BEARNAV_API RepeatResult repeat(RobotBackend& robot, const Aligner& aligner, const Map& map,
                                const RepeatSettings& settings,
                                const TelemetryCallback& on_step = {},
                                const std::atomic<bool>* stop = nullptr);

// The whole teach as the config describes it: robot, frontend, settings, a new map in `map_dir`.
BEARNAV_API TeachResult teach_from_config(const Config& config, const PluginRegistry& registry,
                                          const std::filesystem::path& map_dir,
                                          const std::atomic<bool>* stop = nullptr);
// The whole repeat as the config describes it, with `settings` (the config's, possibly changed).
BEARNAV_API RepeatResult repeat_from_config(const Config& config, const PluginRegistry& registry,
                                            const Map& map, const RepeatSettings& settings,
                                            const TelemetryCallback& on_step = {},
                                            const std::atomic<bool>* stop = nullptr);

// Installs SIGINT and SIGTERM handlers (once) that set the returned flag, so that a teach or a
// repeat ends at its next step and keeps what it recorded.
BEARNAV_API const std::atomic<bool>* stop_on_interrupt();

// Writes telemetry records as CSV (".csv") or JSON lines (any other extension, e.g. ".jsonl").
class BEARNAV_API TelemetryWriter {
 public:
  explicit TelemetryWriter(const std::filesystem::path& file);
  ~TelemetryWriter();
  void write(const TelemetryRecord& record);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bearnav
