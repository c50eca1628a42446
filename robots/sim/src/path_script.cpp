#include "path_script.hpp"

#include <cmath>

#include "bearnav/config.hpp"
#include "bearnav/error.hpp"
#include "bearnav/params.hpp"
#include "shipped_paths.hpp"

namespace bearnav::sim {
namespace {

std::vector<PathSegment> parse_segments(const nlohmann::json& list, const std::string& pointer) {
  if (!list.is_array() || list.empty())
    throw ParamError(pointer, "expected a non-empty list of {\"linear\", \"angular\", \"length\"}");
  std::vector<PathSegment> segments;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string here = pointer + "/" + std::to_string(i);
    if (!list[i].is_object())
      throw ParamError(here, "expected an object {\"linear\", \"angular\", \"length\"}");
    for (const auto& item : list[i].items())
      if (item.key() != "linear" && item.key() != "angular" && item.key() != "length")
        throw ParamError(here + "/" + item.key(),
                         "unknown key; a segment has \"linear\", \"angular\" and \"length\"");
    const Params segment(list[i], here);
    // Forward speed must be positive: the teach and repeat index everything by travelled
    // distance, which a turn on the spot or a reversal would not advance.
    segments.push_back({segment.number_in("linear", 0.01, 5.0),
                        segment.number_in("angular", -10.0, 10.0),
                        segment.number_in("length", 1e-3, 1e5)});
  }
  return segments;
}

}  // namespace

double total_length(const std::vector<PathSegment>& segments) {
  double total = 0.0;
  for (const auto& segment : segments) total += segment.length;
  return total;
}

std::vector<std::string> shipped_path_names() {
  std::vector<std::string> names;
  for (const auto& path : shipped_paths()) names.emplace_back(path.name);
  return names;
}

PathScript resolve_path(const nlohmann::json& value, const std::string& pointer) {
  if (value.is_array()) return {"inline", parse_segments(value, pointer)};
  const std::string names = bearnav::join(shipped_path_names());
  if (!value.is_string())
    throw ParamError(pointer, "expected the name of a shipped path (" + names +
                                  ") or a list of segments");
  for (const auto& path : shipped_paths()) {
    if (value.get<std::string>() != path.name) continue;
    const auto file = nlohmann::json::parse(path.json);
    return {path.name, parse_segments(file.at("segments"), pointer)};
  }
  throw ParamError(pointer, "unknown path \"" + value.get<std::string>() + "\"; shipped paths: " +
                                names + ", or give a list of segments");
}

Pose2D pose_along(const std::vector<PathSegment>& segments, double distance) {
  Pose2D pose;
  for (const auto& segment : segments) {
    const double length = std::min(segment.length, distance);
    const double curvature = segment.angular / segment.linear;
    const double heading = pose.theta + curvature * length;
    if (std::abs(curvature) < 1e-9) {
      pose.x += length * std::cos(pose.theta);
      pose.y += length * std::sin(pose.theta);
    } else {
      pose.x += (std::sin(heading) - std::sin(pose.theta)) / curvature;
      pose.y -= (std::cos(heading) - std::cos(pose.theta)) / curvature;
    }
    pose.theta = heading;
    distance -= length;
    if (distance <= 0) break;
  }
  return pose;
}

std::vector<Pose2D> sample_path(const std::vector<PathSegment>& segments, double step) {
  const double length = total_length(segments);
  std::vector<Pose2D> samples;
  const int pieces = std::max(1, static_cast<int>(std::ceil(length / step)));
  for (int i = 0; i <= pieces; ++i) samples.push_back(pose_along(segments, length * i / pieces));
  return samples;
}

ScriptedOperator::ScriptedOperator(std::vector<PathSegment> segments)
    : segments_(std::move(segments)), length_(total_length(segments_)) {}

OperatorCommand ScriptedOperator::command(const Pose2D& robot) {
  // Newton steps towards the foot of the perpendicular from the robot onto the path; a control
  // step moves it a few centimetres, so the previous foot is a close start.
  for (int iteration = 0; iteration < 3 && progress_ < length_; ++iteration) {
    const Pose2D foot = pose_along(segments_, progress_);
    const double ahead =
        std::cos(foot.theta) * (robot.x - foot.x) + std::sin(foot.theta) * (robot.y - foot.y);
    progress_ = std::min(length_, progress_ + std::max(0.0, ahead));
  }
  if (progress_ >= length_) return {Velocity{}, true};
  // Like a driver, the operator starts each turn a moment early, as the robot takes that long to
  // reach a new velocity.
  constexpr double kAnticipation = 0.15;  // s
  std::size_t i = 0;
  double segment_end = segments_[0].length;
  const auto reached = [&] { return progress_ + kAnticipation * segments_[i].linear; };
  while (segment_end <= reached() && i + 1 < segments_.size()) segment_end += segments_[++i].length;
  const PathSegment& segment = segments_[i];
  // Like a driver, the operator brakes before a slower segment (a sharp turn), not in it. The
  // profile is replayed by distance at a fixed control rate, so a turn that began at the fast speed
  // and ended at the slow one would be entered up to a step late and left up to two steps early in
  // time; at constant speed both ends are late by the same time and the taught turn is kept.
  constexpr double kBrakingAnticipation = 0.5;  // s
  const double braking_end = progress_ + kBrakingAnticipation * segment.linear;
  double linear = segment.linear;
  double start_of_next = segment_end;
  for (std::size_t next = i + 1; next < segments_.size() && start_of_next < braking_end; ++next) {
    linear = std::min(linear, segments_[next].linear);
    start_of_next += segments_[next].length;
  }
  // Gains per metre travelled: the lateral error then obeys e'' + 4e' + 4e = 0 in distance,
  // critically damped, settling within about a metre.
  constexpr double kHeadingGain = 4.0;  // 1/m
  constexpr double kLateralGain = 4.0;  // 1/m^2
  const Pose2D ideal = pose_along(segments_, progress_);
  const double heading_error = std::remainder(ideal.theta - robot.theta, 2 * CV_PI);
  const double left_of_path =
      -std::sin(ideal.theta) * (robot.x - ideal.x) + std::cos(ideal.theta) * (robot.y - ideal.y);
  const double correction = kHeadingGain * heading_error - kLateralGain * left_of_path;
  return {{linear, linear * (segment.angular / segment.linear + correction)}, false};
}

}  // namespace bearnav::sim
