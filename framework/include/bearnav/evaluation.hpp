#pragma once
// Evaluation against the ground truth a simulator records in the map; never used for steering.
// Part of libbearnav_tools (bearnav::tools), not of the runtime library.
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bearnav/engine.hpp"

namespace bearnav {

// `actual` expressed in the frame of `reference`: along its heading and to its left.
struct PositionError {
  double longitudinal = 0.0;
  double lateral = 0.0;
  double total() const { return std::hypot(longitudinal, lateral); }
};
BEARNAV_API PositionError position_error(const Pose2D& reference, const Pose2D& actual);

// The taught ground-truth pose `distance` metres along the path, interpolated between local
// maps; nullopt when the map holds no ground truth.
BEARNAV_API std::optional<Pose2D> taught_pose_at(const Map& map, double distance);

// A repeat with ground truth, summarised the way the paper reports it.
struct ClosedLoopRecord {
  std::vector<TelemetryRecord> steps;
  RepeatResult result;
  // [0]: where the repeat started, [k]: at the end of loop k; all against the taught start.
  std::vector<PositionError> loop_errors;
};
// Throws Error when the map or the backend has no ground truth.
BEARNAV_API ClosedLoopRecord evaluate_closed_loop(const Map& map, std::vector<TelemetryRecord> steps,
                                                  RepeatResult result);
// repeat_from_config keeping every step, then evaluate_closed_loop.
BEARNAV_API ClosedLoopRecord repeat_and_evaluate(const Config& config,
                                                 const PluginRegistry& registry, const Map& map,
                                                 const RepeatSettings& settings,
                                                 const RunHooks& hooks = {});
// One row per loop: loop,longitudinal_m,lateral_m,error_m.
BEARNAV_API void write_loop_errors_csv(const std::filesystem::path& file,
                                       const ClosedLoopRecord& record);
// Error against the taught pose at the same distance, along the first loop.
BEARNAV_API std::vector<std::pair<double, PositionError>> first_loop_errors(
    const Map& map, const ClosedLoopRecord& record);

// Taught vs repeated trajectories, the error at the end of each loop, and the error along the
// first loop, stacked into one picture.
BEARNAV_API cv::Mat plot_closed_loop(const Map& map, const ClosedLoopRecord& record,
                                     const std::string& title);

}  // namespace bearnav
