#include <cmath>
#include <fstream>
#include <iomanip>

#include "bearnav/engine.hpp"

namespace bearnav {

struct TelemetryWriter::Impl {
  std::filesystem::path file;
  std::ofstream out;
  bool csv = false;
};

namespace {

const char* const kCsvHeader =
    "time,traversal,distance,map_index,features,matches,votes,conclusive,shift_px,bearing_rad,"
    "correction,linear,angular,odom_x,odom_y,odom_theta,gt_x,gt_y,gt_theta,odometry_age,camera_age,"
    "camera_fresh,overruns,step_ms";

// Raised when a field changes meaning or goes away; readers check it.
constexpr int kTelemetrySchema = 2;

// JSON has no infinity: an age before the first message is written as null.
nlohmann::json age_json(double age) { return std::isfinite(age) ? nlohmann::json(age) : nullptr; }

nlohmann::json pose_json(const Pose2D& pose) {
  return {{"x", pose.x}, {"y", pose.y}, {"theta", pose.theta}};
}

}  // namespace

nlohmann::json telemetry_json(const TelemetryRecord& r) {
  nlohmann::json line = {
      {"schema", kTelemetrySchema},
      {"time", r.time},           {"traversal", r.traversal},   {"distance", r.distance},
      {"map_index", r.map_index}, {"distance_correction", r.distance_correction},
      {"maps_compared", r.maps_compared}, {"replay_pace", r.replay_pace},
      {"features", r.features},     {"matches", r.matches},
      {"votes", r.votes},         {"conclusive", r.conclusive}, {"shift_px", r.shift_px},
      {"bearing_rad", r.bearing_rad}, {"correction", r.correction},
      {"command", {{"linear", r.command.linear}, {"angular", r.command.angular}}},
      {"odometry", pose_json(r.odometry)},
      {"odometry_age", age_json(r.odometry_age)}, {"camera_age", age_json(r.camera_age)},
      {"camera_fresh", r.camera_fresh}, {"overruns", r.overruns}, {"step_ms", r.step_ms}};
  if (r.ground_truth) line["ground_truth"] = pose_json(*r.ground_truth);
  if (r.lateral) line["lateral"] = *r.lateral;
  return line;
}

TelemetryWriter::TelemetryWriter(const std::filesystem::path& file)
    : impl_(std::make_unique<Impl>()) {
  impl_->file = file;
  impl_->csv = file.extension() == ".csv";
  impl_->out.open(file);
  if (!impl_->out) throw Error(file.string() + ": cannot write the telemetry file");
  impl_->out << std::setprecision(9);
  if (impl_->csv) impl_->out << kCsvHeader << '\n';
}

TelemetryWriter::~TelemetryWriter() = default;

void TelemetryWriter::write(const TelemetryRecord& r) {
  std::ostream& out = impl_->out;
  if (impl_->csv) {
    out << r.time << ',' << r.traversal << ',' << r.distance << ',' << r.map_index << ','
        << r.features << ',' << r.matches << ',' << r.votes << ',' << (r.conclusive ? 1 : 0) << ','
        << r.shift_px << ',' << r.bearing_rad << ',' << r.correction << ',' << r.command.linear
        << ',' << r.command.angular << ',' << r.odometry.x << ',' << r.odometry.y << ','
        << r.odometry.theta;
    if (r.ground_truth)
      out << ',' << r.ground_truth->x << ',' << r.ground_truth->y << ',' << r.ground_truth->theta;
    else
      out << ",,,";
    out << ',' << r.odometry_age << ',' << r.camera_age << ',' << (r.camera_fresh ? 1 : 0) << ','
        << r.overruns << ',' << r.step_ms << '\n';
  } else {
    out << telemetry_json(r).dump() << '\n';
  }
  if (!out) throw Error(impl_->file.string() + ": writing telemetry failed (disk full?)");
}

}  // namespace bearnav
