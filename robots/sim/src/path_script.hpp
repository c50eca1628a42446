#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bearnav/robot.hpp"

namespace bearnav::sim {

// One piece of a taught path as the operator drives it: constant velocities over `length` metres.
struct PathSegment {
  double linear = 0.0;   // m/s, > 0: the path is driven forwards
  double angular = 0.0;  // rad/s
  double length = 0.0;   // metres
};

double total_length(const std::vector<PathSegment>& segments);

struct PathScript {
  std::string name;  // the shipped path's name, or "inline"
  std::vector<PathSegment> segments;
};

// The value of the "path" parameter: the name of a shipped path or an inline list of segments
// ({"linear", "angular", "length"}). Throws ParamError at `pointer` naming the bad entry.
PathScript resolve_path(const nlohmann::json& value, const std::string& pointer);

std::vector<std::string> shipped_path_names();

// The ideal pose `distance` metres along the path, which starts at the origin facing +x; beyond
// the end, the end pose.
Pose2D pose_along(const std::vector<PathSegment>& segments, double distance);

// The ideal geometry of the path: a pose every `step` metres and at the end.
std::vector<Pose2D> sample_path(const std::vector<PathSegment>& segments, double step);

// Replays a path as the operator's commands during teaching: the velocities of the segment the
// robot is beside, corrected the way a person steering by eye corrects, towards the path. So the
// taught track keeps the script's shape whatever the slip, the acceleration limits or the control
// rate. The operator watches the real robot, which the engine never sees.
class ScriptedOperator {
 public:
  explicit ScriptedOperator(std::vector<PathSegment> segments);

  // `robot`: the real pose. Finished once the robot is level with the path's end.
  OperatorCommand command(const Pose2D& robot);

 private:
  std::vector<PathSegment> segments_;
  double length_ = 0.0;
  double progress_ = 0.0;  // metres along the path the robot is level with; never decreases
};

}  // namespace bearnav::sim
