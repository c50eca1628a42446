// Closed-loop evaluation against the ground truth a simulator records: what the demo, the
// experiments and the tests measure, kept out of the runtime library a robot carries.
#include "bearnav/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "bearnav/plot.hpp"

namespace bearnav {
namespace {

double wrap_angle(double angle) { return std::remainder(angle, 2.0 * CV_PI); }

plot::Series series(const std::string& label, plot::Style style) {
  plot::Series series;
  series.label = label;
  series.style = style;
  return series;
}

plot::Axes axes(const std::string& title, const std::string& x_label, const std::string& y_label) {
  plot::Axes axes;
  axes.title = title;
  axes.x_label = x_label;
  axes.y_label = y_label;
  return axes;
}

const Pose2D& ground_truth_of(const LocalMap& local_map) {
  if (!local_map.ground_truth)
    throw Error("the map holds no ground truth (it was taught on a backend without one); "
                "closed-loop errors need a simulator");
  return *local_map.ground_truth;
}

}  // namespace

PositionError position_error(const Pose2D& reference, const Pose2D& actual) {
  const double dx = actual.x - reference.x;
  const double dy = actual.y - reference.y;
  const double c = std::cos(reference.theta), s = std::sin(reference.theta);
  return {c * dx + s * dy, -s * dx + c * dy};
}

std::optional<Pose2D> taught_pose_at(const Map& map, double distance) {
  const std::vector<LocalMap>& maps = map.local_maps();
  if (maps.empty() || !maps.front().ground_truth) return std::nullopt;
  auto next = std::lower_bound(maps.begin(), maps.end(), distance,
                               [](const LocalMap& m, double d) { return m.distance < d; });
  if (next == maps.begin()) return ground_truth_of(maps.front());
  if (next == maps.end()) return ground_truth_of(maps.back());
  const LocalMap& before = *std::prev(next);
  const Pose2D& a = ground_truth_of(before);
  const Pose2D& b = ground_truth_of(*next);
  const double span = next->distance - before.distance;
  Pose2D pose = pose_between(a, b, span > 0.0 ? (distance - before.distance) / span : 0.0);
  pose.theta = wrap_angle(pose.theta);
  return pose;
}

ClosedLoopRecord evaluate_closed_loop(const Map& map, std::vector<TelemetryRecord> steps,
                                      RepeatResult result) {
  if (map.local_map_count() == 0) throw Error("the map has no local maps to evaluate against");
  const Pose2D start = ground_truth_of(*map.local_map(0));
  if (steps.empty() || !steps.front().ground_truth)
    throw Error("the repeat recorded no ground truth; closed-loop errors need a simulator");
  ClosedLoopRecord record;
  record.loop_errors.push_back(position_error(start, *steps.front().ground_truth));
  for (const LoopEnd& loop : result.loops)
    if (loop.ground_truth) record.loop_errors.push_back(position_error(start, *loop.ground_truth));
  record.steps = std::move(steps);
  record.result = std::move(result);
  return record;
}

ClosedLoopRecord repeat_and_evaluate(const Config& config, const PluginRegistry& registry,
                                     const Map& map, const RepeatSettings& settings,
                                     const RunHooks& hooks) {
  std::vector<TelemetryRecord> steps;
  RunHooks keep_steps = hooks;
  keep_steps.on_step = [&](const StepSnapshot& snapshot) {
    steps.push_back(*snapshot.record);
    if (hooks.on_step) hooks.on_step(snapshot);
  };
  RepeatResult result = repeat_from_config(config, registry, map, settings, keep_steps);
  return evaluate_closed_loop(map, std::move(steps), std::move(result));
}

void write_loop_errors_csv(const std::filesystem::path& file, const ClosedLoopRecord& record) {
  std::ofstream out(file);
  out << "loop,longitudinal_m,lateral_m,error_m\n";
  for (std::size_t loop = 0; loop < record.loop_errors.size(); ++loop) {
    const PositionError& e = record.loop_errors[loop];
    out << loop << ',' << e.longitudinal << ',' << e.lateral << ',' << e.total() << '\n';
  }
  if (!out) throw Error(file.string() + ": cannot write the loop errors");
}

std::vector<std::pair<double, PositionError>> first_loop_errors(const Map& map,
                                                                const ClosedLoopRecord& record) {
  std::vector<std::pair<double, PositionError>> errors;
  for (const TelemetryRecord& step : record.steps) {
    if (step.traversal != 0 || !step.ground_truth) continue;
    const std::optional<Pose2D> taught = taught_pose_at(map, step.distance);
    if (taught) errors.emplace_back(step.distance, position_error(*taught, *step.ground_truth));
  }
  return errors;
}

cv::Mat plot_closed_loop(const Map& map, const ClosedLoopRecord& record, const std::string& title) {
  plot::Series taught = series("taught", plot::Style::Line);
  taught.color = cv::Scalar(0, 0, 0);
  for (const LocalMap& local_map : map.local_maps()) {
    taught.x.push_back(ground_truth_of(local_map).x);
    taught.y.push_back(ground_truth_of(local_map).y);
  }
  // Loops 1 and 2 on their own, the rest as one line: the later loops lie on top of each other.
  std::vector<plot::Series> paths(3);
  paths[0].label = "repeat, loop 1";
  paths[1].label = "repeat, loop 2";
  paths[2].label = "repeat, loops 3+";
  paths[2].color = cv::Scalar(170, 170, 170);
  for (const TelemetryRecord& step : record.steps) {
    if (!step.ground_truth) continue;
    plot::Series& loop = paths[std::min(step.traversal, 2)];
    loop.x.push_back(step.ground_truth->x);
    loop.y.push_back(step.ground_truth->y);
  }
  std::vector<plot::Series> trajectories = {taught};
  for (auto& loop : paths)
    if (!loop.x.empty()) trajectories.push_back(std::move(loop));
  plot::Axes trajectory_axes =
      axes(title + ": taught and repeated paths (ground truth)", "x [m]", "y [m]");
  trajectory_axes.equal_aspect = true;

  plot::Series total = series("position error", plot::Style::LinePoints);
  plot::Series lateral = series("|lateral|", plot::Style::LinePoints);
  plot::Series longitudinal = series("|longitudinal|", plot::Style::LinePoints);
  for (std::size_t loop = 0; loop < record.loop_errors.size(); ++loop) {
    const PositionError& e = record.loop_errors[loop];
    for (auto* line : {&total, &lateral, &longitudinal}) line->x.push_back(double(loop));
    total.y.push_back(e.total());
    lateral.y.push_back(std::abs(e.lateral));
    longitudinal.y.push_back(std::abs(e.longitudinal));
  }
  plot::Axes loop_axes = axes("error at the path start after each loop (0: start of the repeat)",
                              "loops completed", "error [m]");
  loop_axes.y_min = 0.0;

  plot::Series along_total = series("position error", plot::Style::Line);
  plot::Series along_lateral = series("lateral", plot::Style::Line);
  plot::Series along_longitudinal = series("longitudinal", plot::Style::Line);
  for (const auto& [distance, e] : first_loop_errors(map, record)) {
    for (auto* line : {&along_total, &along_lateral, &along_longitudinal})
      line->x.push_back(distance);
    along_total.y.push_back(e.total());
    along_lateral.y.push_back(e.lateral);
    along_longitudinal.y.push_back(e.longitudinal);
  }
  const plot::Axes along_axes =
      axes("error along the first loop, against the taught pose at the same distance",
           "distance along the path [m]", "error [m]");

  return plot::stack_vertically(
      {plot::xy_chart(trajectory_axes, trajectories, {900, 700}),
       plot::xy_chart(loop_axes, {total, lateral, longitudinal}),
       plot::xy_chart(along_axes, {along_total, along_lateral, along_longitudinal})});
}

}  // namespace bearnav
