#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "bearnav/engine.hpp"
#include "bearnav/image_io.hpp"
#include "safe_loop.hpp"

namespace bearnav {
namespace {

// Seconds of robot time between two progress lines.
constexpr double kProgressPeriod = 1.0;
// The end of the path gets a local map of its own when the last one lies at least this many map
// spacings before it.
constexpr double kEndMapMinGap = 0.25;

bool same_velocity(const Velocity& a, const Velocity& b) {
  return a.linear == b.linear && a.angular == b.angular;
}

}  // namespace

NothingRecorded::~NothingRecorded() = default;

TeachResult teach(RobotBackend& backend, const FeaturePipeline& pipeline, MapWriter& writer,
                  const TeachSettings& settings, const RunHooks& hooks) {
  const SafetySettings& safety = settings.safety;
  detail::RobotGuard robot(backend, safety, settings.control_period);
  detail::ControlClock clock(robot, settings.control_period);
  detail::ObserverFanout observers(backend, hooks, /*teaching=*/true);
  TeachResult result;
  TelemetryRecord record;
  try {
    detail::wait_for_sensors(robot, clock, safety, /*need_camera=*/true, hooks);
    double age = 0.0;
    const double start_distance = detail::fresh_odometry(robot, safety, &age).distance;
    const double run_start = clock.elapsed();
    double next_map_distance = 0.0;
    double last_map_distance = 0.0;
    const auto record_local_map = [&](double distance, const Pose2D& pose, const cv::Mat& image) {
      LocalMap local_map;
      local_map.distance = distance;
      local_map.odometry_pose = pose;
      local_map.ground_truth = robot.locked([](RobotBackend& r) { return r.ground_truth(); });
      local_map.features = pipeline.extract(image);
      local_map.thumbnail = make_thumbnail(image, settings.thumbnail_width);
      writer.add_local_map(local_map);
      writer.commit(distance);
      return local_map;
    };
    double next_report = 0.0;
    std::optional<Velocity> recorded;
    bool operator_finished = false;

    while (true) {
      if (hooks.stop && hooks.stop->load()) {
        result.interrupted = true;
        break;
      }
      const double now = clock.elapsed() - run_start;
      record.time = now;
      if (now >= settings.max_duration) {
        result.timed_out = true;
        break;
      }
      const auto step_start = std::chrono::steady_clock::now();
      const std::optional<OperatorCommand> command =
          robot.locked([](RobotBackend& r) { return r.operator_command(); });
      if (!command)
        throw Error("the robot backend has no operator to teach a path; use a backend that "
                    "reports operator commands (a joystick, or the simulator's scripted operator)");
      if (command->finished) {
        operator_finished = true;
        break;
      }

      const Odometry odometry = detail::fresh_odometry(robot, safety, &record.odometry_age);
      const double distance = odometry.distance - start_distance;
      // The profile holds what the robot may do: the operator's command within the speed limits.
      const VelocityLimits& limits = robot.limits();
      const Velocity wanted{std::clamp(command->velocity.linear, -limits.max_linear, limits.max_linear),
                            std::clamp(command->velocity.angular, -limits.max_angular,
                                       limits.max_angular)};
      if (!recorded || !same_velocity(*recorded, wanted)) {
        writer.add_profile_entry({distance, wanted.linear, wanted.angular});
        recorded = wanted;
      }
      record.command = robot.command(wanted);

      StepSnapshot snapshot;
      snapshot.teaching = true;
      const CameraFrame frame =
          detail::current_frame(robot, safety, &record.camera_age, &record.camera_fresh);
      snapshot.image = frame.image;
      LocalMap local_map;
      if (distance >= next_map_distance && record.camera_fresh) {
        local_map = record_local_map(distance, odometry.pose, frame.image);
        last_map_distance = distance;
        snapshot.view = &local_map.features;
        snapshot.local_map = &local_map;
        // One image per step: when a step covers several spacings the missed places stay empty.
        next_map_distance =
            (std::floor(distance / settings.map_spacing + 1e-9) + 1.0) * settings.map_spacing;
      }
      record.distance = distance;
      record.odometry = odometry.pose;
      record.ground_truth = robot.locked([](RobotBackend& r) { return r.ground_truth(); });
      record.map_index = writer.local_maps();
      record.features = snapshot.view ? static_cast<int>(snapshot.view->keypoints.size()) : 0;
      record.overruns = clock.overruns();
      record.step_ms = std::chrono::duration<double, std::milli>(
                           std::chrono::steady_clock::now() - step_start).count();
      snapshot.record = &record;
      observers.step(snapshot);
      if (hooks.on_status && now >= next_report) {
        std::ostringstream line;
        line << std::fixed << std::setprecision(2) << "teaching: " << distance << " m, "
             << writer.local_maps() << " local maps";
        hooks.on_status(line.str());
        next_report = now + kProgressPeriod;
      }
      clock.step();
    }

    robot.stop();
    double age_at_end = 0.0;
    const Odometry at_end = detail::fresh_odometry(robot, safety, &age_at_end);
    result.path_length = at_end.distance - start_distance;
    // Where the operator ends the path, a local map of its own unless the last is near: without
    // it the path's last stretch (up to a spacing, where a repeat's loops end) had local maps
    // behind it only, and the visual localiser measured views in its last 0.1 m 3-4 cm short of
    // their place (the oval by day). Taken once the robot is stopped, so that it does not drive
    // on while the features are extracted.
    if (operator_finished && settings.local_map_at_end) {
      const CameraFrame frame =
          detail::current_frame(robot, safety, &record.camera_age, &record.camera_fresh);
      const double gap = result.path_length - last_map_distance;
      if (gap >= kEndMapMinGap * settings.map_spacing && record.camera_fresh)
        record_local_map(result.path_length, at_end.pose, frame.image);
    }
    result.duration = clock.elapsed() - run_start;
    result.overruns = clock.overruns();
    result.profile_entries = writer.profile_entries();
    result.local_maps = writer.local_maps();
    if (result.local_maps == 0 || result.path_length < settings.map_spacing) {
      std::ostringstream why;
      why << std::fixed << std::setprecision(2) << "the teach recorded " << result.local_maps
          << " local maps over " << result.path_length << " m, less than one map spacing ("
          << settings.map_spacing << " m): there is no path to repeat; the map is not marked "
          << "complete";
      throw NothingRecorded(why.str());
    }
    writer.finish(result.path_length);
  } catch (...) {
    observers.stopped(record);
    throw;  // the guard stops the robot while this unwinds
  }
  observers.end(result.interrupted ? "interrupted" : "finished");
  return result;
}

}  // namespace bearnav
