#pragma once
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "bearnav/export.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/robot.hpp"

namespace bearnav {

struct LocalMap;

// One control step of a teach or a repeat, as telemetry records it.
struct TelemetryRecord {
  double time = 0.0;      // seconds since the run started, on the robot's clock
  int traversal = 0;      // 0-based loop number
  // Distance along the path in this traversal: repeat: the odometric distance plus
  // distance_correction, the distance the profile is replayed at; teach: odometric.
  double distance = 0.0;
  std::size_t map_index = 0;  // repeat: the local map compared with; teach: local maps so far
  double distance_correction = 0.0;  // repeat: metres the localiser added to the odometric distance
  int maps_compared = 0;  // repeat: local maps the localiser aligned the view with
  // repeat: profile metres replayed per metre of the path while the localiser's correction takes
  // up an offset (Localisation::replay_pace); the profile's turns follow it
  double replay_pace = 1.0;
  // repeat: metres left of the taught path where the localiser measured it this step
  std::optional<double> lateral;
  int features = 0;  // in the current view
  int matches = 0;
  int votes = 0;  // matches that agree with the winning shift
  bool conclusive = false;
  double shift_px = 0.0;
  double bearing_rad = 0.0;  // heading error seen by the camera, positive: turn left to fix
  double correction = 0.0;   // rad/s added to the profile's angular velocity
  Velocity command;          // as sent, after the limits
  Pose2D odometry;
  std::optional<Pose2D> ground_truth;
  double odometry_age = 0.0;  // seconds since the odometry used in this step arrived
  double camera_age = 0.0;    // seconds since the camera frame arrived; infinite before the first
  bool camera_fresh = false;  // the frame was young enough to be aligned
  int overruns = 0;           // control periods missed so far in this run
  double step_ms = 0.0;       // wall time the step's computation took
};

// What one step saw, for live views and debug topics. Pointers are valid during the call only;
// an observer that keeps anything copies it.
struct StepSnapshot {
  const TelemetryRecord* record = nullptr;
  cv::Mat image;                          // the camera frame of this step; may be empty
  const Features* view = nullptr;         // features extracted from it, when extracted
  const LocalMap* local_map = nullptr;    // repeat: the local map compared with
  const AlignResult* aligned = nullptr;   // repeat: matches and vote, when aligned
  bool teaching = false;
};

// Receives every step of a run, on the control loop's thread, right after the step's command went
// out: it must return quickly and never throw into the loop (the engine logs and drops its errors).
class BEARNAV_API StepObserver {
 public:
  virtual ~StepObserver();
  virtual void on_step(const StepSnapshot& snapshot) = 0;
  // The run ended: `message` says how (done, interrupted, the error that stopped it).
  virtual void on_end(const std::string& message) { (void)message; }
};

}  // namespace bearnav
