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
#include "bearnav/localiser.hpp"
#include "bearnav/map.hpp"
#include "bearnav/observer.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/robot.hpp"

namespace bearnav {

// The teach-and-repeat engine of the paper: teaching records the operator's velocities by
// travelled distance (the path profile) and a local map of image features every map_spacing
// metres; repeating replays the profile and corrects only the heading from the image shift.

// How the engine watches the robot; shared by teach and repeat. Ages are measured on the robot's
// clock (RobotBackend::now()) against the stamps of what it received.
struct SafetySettings {
  double startup_timeout = 10.0;  // seconds to wait for the first odometry and camera frame
  double sensor_timeout = 0.5;    // odometry older than this stops the robot and ends the run
  double camera_timeout = 0.5;    // a frame older than this is not aligned (profile only)
  double camera_stop_timeout = 2.0;  // a camera silent this long stops the robot and ends the run
  // A live robot gets the last command re-sent every control period while a step runs long, and
  // zero once a step has overrun this many periods.
  int max_overrun_periods = 3;
  // Commands are clamped to these; a zero takes the robot backend's own limit.
  VelocityLimits limits;
};

struct TeachSettings {
  double map_spacing = 0.2;     // metres of odometric distance between local maps
  // Also a local map where the operator ends the path (unless the last is within a quarter
  // spacing of it); false: the paper's teach, local maps at the spacing only.
  bool local_map_at_end = true;
  double control_period = 0.1;  // seconds per loop step
  double max_duration = 3600;   // seconds of robot time; ends a teach whose operator never stops
  int thumbnail_width = 64;     // pixels; 0 stores no thumbnails
  MapWriteOptions write;
  SafetySettings safety;
};

enum class RepeatMode {
  ProfileAndVision,  // the paper's method
  ProfileOnly,       // ablation: no visual correction
  VisionOnly,        // ablation: constant forward speed, heading from vision alone
};
BEARNAV_API RepeatMode parse_repeat_mode(const std::string& text);  // throws Error
BEARNAV_API std::string to_string(RepeatMode mode);

// Maps that learn (off by default): what a repeat sees is folded back into the map it repeats,
// in learned.bin (maps/FORMAT.md "Version 3"). The learner tracks the heading error on its own:
// it takes it from a sure vote, carries it forward by the robot's turn against the taught turn,
// and corrects it with the votes that agree. What the best view of a visit saw and the local map
// did not explain is added, shifted into map coordinates, as a second experience that a vote the
// taught features leave inconclusive is taken again with (MapLearner). A visit whose vote compared
// the learned features rates each by whether some step matched it at the tracked shift; learned
// features that keep failing are retired. Taught features are never retired.
struct LearningSettings {
  bool enabled = false;
  // A vote this sure starts (or restarts) the tracked heading error: at least min_support
  // inliers, and at least min_confidence of the considered matches among them.
  int min_support = 20;
  double min_confidence = 0.6;
  double agree_px = 6.0;  // a vote or a match this close to the tracked shift agrees with it
  int lost_steps = 40;    // steps without an agreeing vote after which the track is dropped
  double max_rating = 10.0;    // ratings saturate here, so that an old feature can still fail
  double retire_below = -3.0;  // a learned feature rated this low leaves the local map
  // Features a local map may hold, in views' worth of features (the most a view gave).
  double capacity = 2.0;
  // Features added per visit, as a fraction of a view's.
  double max_added = 0.25;
  MapWriteOptions write;  // from /map/fsync
};

struct RepeatSettings {
  RepeatMode mode = RepeatMode::ProfileAndVision;
  // rad/s of steering per radian of bearing error, so it does not depend on the image width.
  double gain = 1.0;
  double max_correction = 1.0;  // rad/s, the largest visual correction added to the profile
  // Where the localiser measured the robot's offset to the side of the taught path, the bearing
  // it steers to is the vote's less atan(offset / lateral_lookahead): toward the path, meeting it
  // about this many metres ahead. 0: by the vote alone, as the paper (and this struct's default;
  // the built-in config's is 0.3).
  double lateral_lookahead = 0.0;
  int traversals = 1;           // loops of the path, each starting where the last one ended
  double control_period = 0.1;  // seconds per loop step
  double vision_only_speed = 0.3;  // m/s in VisionOnly mode
  // Seconds of robot time without progress along the path after which the repeat gives up
  // (a profile that stops the robot, a robot held by an obstacle).
  double stall_timeout = 30.0;
  // After this many steps in a row without a conclusive vote (0: never), drive at
  // inconclusive_speed times the profile's speed until a vote is conclusive again.
  int inconclusive_streak = 0;
  double inconclusive_speed = 0.5;
  LearningSettings learning;
  SafetySettings safety;
  // Which local map to steer by and how to correct the replayed distance; repeat_from_config
  // builds the config's "localiser" when this is unset. Unset in repeat(): the paper's choice,
  // the local map nearest the odometric distance, uncorrected.
  std::shared_ptr<Localiser> localiser;
};

// Reads the "teach", "repeat" and "map" sections; errors name the config file and pointer.
BEARNAV_API TeachSettings teach_settings(const Config& config);
BEARNAV_API RepeatSettings repeat_settings(const Config& config);

// The robot backend named by the config's "robot" section.
BEARNAV_API std::shared_ptr<RobotBackend> make_robot(const Config& config,
                                                     const PluginRegistry& registry);
// The localiser named by the config's "localiser" section.
BEARNAV_API std::shared_ptr<Localiser> make_localiser(const Config& config,
                                                      const PluginRegistry& registry);

// What a new map records about how it was made: the frontend's plugins with their versions and
// full parameters (the config's merged over the plugins' defaults).
BEARNAV_API MapManifest describe_map(const Config& config, const PluginRegistry& registry,
                                     const FeaturePipeline& pipeline, const RobotBackend& robot,
                                     const TeachSettings& settings);
// The same for a map made without a robot (an import): the camera is given, the robot left empty.
BEARNAV_API MapManifest describe_map(const Config& config, const PluginRegistry& registry,
                                     const FeaturePipeline& pipeline, const CameraInfo& camera,
                                     const TeachSettings& settings);

// What a run reports besides its steps. Every hook is optional.
struct RunHooks {
  // After each step's command went out; also given to the robot's own observer().
  std::function<void(const StepSnapshot&)> on_step;
  // Progress and "waiting for ..." lines, one at a time, without a newline.
  std::function<void(const std::string&)> on_status;
  // Set (by a signal handler) to end the run at its next step, keeping what it recorded.
  const std::atomic<bool>* stop = nullptr;
};

struct TeachResult {
  double path_length = 0.0;
  double duration = 0.0;  // seconds of robot time
  std::size_t profile_entries = 0;
  std::size_t local_maps = 0;
  bool interrupted = false;  // stopped by the stop flag rather than by the operator
  bool timed_out = false;    // stopped by max_duration
  int overruns = 0;          // control periods missed
};

// A teach that ended without a path to repeat: no local map, or less than one map spacing.
class BEARNAV_API NothingRecorded : public Error {
 public:
  using Error::Error;
  ~NothingRecorded() override;
};

// Drives the robot by its operator until the operator finishes, the stop flag is set, or
// max_duration passes, committing the map after every local map so that a teach killed at any
// point leaves a loadable map. The robot is stopped on every way out. Throws Error when the
// backend has no operator, when a sensor stays silent (at startup or past its timeout), and when
// the teach recorded no local map or a path shorter than one map spacing (the map is then left
// incomplete).
BEARNAV_API TeachResult teach(RobotBackend& robot, const FeaturePipeline& pipeline,
                              MapWriter& writer, const TeachSettings& settings,
                              const RunHooks& hooks = {});

// Where a traversal ended: the robot state when its distance reached the path length,
// interpolated between the two steps around that moment.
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
  int overruns = 0;  // control periods missed
};

// Repeats the map's path `traversals` times from where the robot stands, taken as the path start.
// The robot is stopped on every way out. Throws Error when the pipeline's descriptor differs from
// the map's, and when a sensor stays silent (at startup or past its timeout).
BEARNAV_API RepeatResult repeat(RobotBackend& robot, const Aligner& aligner, const Map& map,
                                const RepeatSettings& settings, const RunHooks& hooks = {});

// The whole teach as the config describes it: robot, frontend, settings, a new map in `map_dir`.
// A teach that fails before recording a local map removes the folder it made.
BEARNAV_API TeachResult teach_from_config(const Config& config, const PluginRegistry& registry,
                                          const std::filesystem::path& map_dir,
                                          const RunHooks& hooks = {});
// The whole repeat as the config describes it, with `settings` (the config's, possibly changed).
// Throws Error naming the parameter when the configured frontend's descriptor-affecting
// parameters or plugin versions differ from the map's.
BEARNAV_API RepeatResult repeat_from_config(const Config& config, const PluginRegistry& registry,
                                            const Map& map, const RepeatSettings& settings,
                                            const RunHooks& hooks = {});

// Installs SIGINT and SIGTERM handlers (once) that set the returned flag, so that a teach or a
// repeat ends at its next step and keeps what it recorded.
BEARNAV_API const std::atomic<bool>* stop_on_interrupt();

// One record as a telemetry JSON line holds it, "schema" field included; ages before the first
// message are null (JSON has no infinity).
BEARNAV_API nlohmann::json telemetry_json(const TelemetryRecord& record);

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
