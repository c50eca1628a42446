#include <algorithm>
#include <chrono>
#include <cmath>

#include "bearnav/engine.hpp"
#include "bearnav/learning.hpp"
#include "bearnav/localiser.hpp"
#include "inconclusive.hpp"
#include "safe_loop.hpp"

namespace bearnav {
namespace {

void check_camera(const Map& map, const CameraInfo& camera) {
  const CameraInfo& taught = map.manifest().camera;
  if (taught.width > 0 && (taught.width != camera.width || taught.height != camera.height))
    throw Error("the map was taught with a " + std::to_string(taught.width) + "x" +
                std::to_string(taught.height) + " camera image, the robot's camera gives " +
                std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                "; feature positions would not correspond");
  if (!(camera.horizontal_fov_rad > 0.0) || camera.width <= 0)
    throw Error("the robot backend reports no camera field of view or width; the heading "
                "correction needs both to turn pixels into radians");
}

// The heading error the camera sees. A scene shifted right in the view (shift_px > 0) means the
// robot has turned left of the taught heading, so the bearing that corrects it is negative.
double bearing_from_shift(double shift_px, const CameraInfo& camera) {
  return -shift_px * camera.horizontal_fov_rad / camera.width;
}

// The angular velocity that makes, over the coming control period, the turn the profile makes
// over the stretch of it the period replays: the distance it drives times replay_pace, the
// localiser's (1 but where its correction takes up an offset; bounded to a stop or twice the
// pace). Sampling the profile once per period instead drops or adds a whole period of turning
// wherever an entry boundary falls inside it, which on sharp corners at changing speed adds up
// to degrees per corner.
double profile_angular(const Map& map, double distance, const ProfileEntry& here, double period,
                       double replay_pace) {
  if (!(here.linear > 0.0)) return here.angular;
  const double ahead = here.linear * period * std::clamp(replay_pace, 0.0, 2.0);
  if (!(ahead > 0.0)) return 0.0;
  return map.turn_between(distance, distance + ahead) / period;
}

// Where the robot was when its distance reached `length`, the loop's end: between the last
// step, short of it, and this one (`distance`, `now`, `odometry`, `ground_truth`), in proportion
// of the distance. The step itself lies up to one step's travel past the end (3 cm at 0.3 m/s and
// 10 Hz), which the loop end's error would otherwise count.
LoopEnd loop_end(int traversal, const TelemetryRecord* last, double length, double distance,
                 double now, const Pose2D& odometry, const std::optional<Pose2D>& ground_truth) {
  LoopEnd end{traversal, now, odometry, ground_truth};
  if (!last || !(distance > last->distance)) return end;
  const double t = std::clamp((length - last->distance) / (distance - last->distance), 0.0, 1.0);
  end.time = last->time + t * (now - last->time);
  end.odometry = pose_between(last->odometry, odometry, t);
  if (last->ground_truth && ground_truth)
    end.ground_truth = pose_between(*last->ground_truth, *ground_truth, t);
  return end;
}

// The localiser reads the taught features of the local maps the repeat steers by.
class LearnerLocalMaps final : public LocalMapSource {
 public:
  explicit LearnerLocalMaps(MapLearner& learner) : learner_(learner) {}
  std::shared_ptr<const LocalMap> local_map(std::size_t index) const override {
    return learner_.taught(index);
  }

 private:
  MapLearner& learner_;
};

}  // namespace

RepeatResult repeat(RobotBackend& backend, const Aligner& aligner, const Map& map,
                    const RepeatSettings& settings, const RunHooks& hooks) {
  const bool use_vision = settings.mode != RepeatMode::ProfileOnly;
  const CameraInfo camera = backend.camera_info();
  if (use_vision) {
    map.check_compatible(aligner.pipeline());
    check_camera(map, camera);
    if (map.local_map_count() == 0) throw Error("the map holds no local maps to steer by");
  }
  // Where the operator stopped: a repeat to the taught length, coasting included, could stall
  // millimetres short of it.
  double length = map.repeat_length();
  if (!(length > 0.0)) throw Error("the map's path has zero length; nothing to repeat");
  if (settings.traversals < 1) throw Error("repeat: traversals must be at least 1");

  // Before the guard, so that on the way out the robot is stopped first and the learner's queued
  // commits are waited for after.
  MapLearner learner(map, use_vision ? settings.learning : LearningSettings{}, hooks);
  const LearnerLocalMaps local_maps(learner);
  const SafetySettings& safety = settings.safety;
  detail::RobotGuard robot(backend, safety, settings.control_period);
  detail::ControlClock clock(robot, settings.control_period);
  detail::ObserverFanout observers(backend, hooks, /*teaching=*/false);
  RepeatResult result;
  TelemetryRecord record;
  detail::InconclusiveSlowdown slowdown(settings.inconclusive_streak, settings.inconclusive_speed);
  const cv::Size image_size(camera.width, camera.height);
  try {
    detail::wait_for_sensors(robot, clock, safety, use_vision, hooks);
    if (settings.localiser) {
      settings.localiser->reset();
      // Never past the operator's end: the profile stops there.
      if (use_vision)
        if (const auto closes = settings.localiser->closes_at(
                {0.0, &map, nullptr, &aligner, image_size, &local_maps});
            closes && *closes > 0.0 && *closes < length)
          length = *closes;
    }
    double age = 0.0;
    const double start_distance = detail::fresh_odometry(robot, safety, &age).distance;
    double traversal_start = 0.0;
    double progress_distance = start_distance;
    double progress_time = clock.elapsed();
    const double run_start = progress_time;
    bool stepped = false;  // `record` holds a step of this run

    while (true) {
      if (hooks.stop && hooks.stop->load()) {
        result.interrupted = true;
        break;
      }
      learner.rethrow_write_failure();
      const auto step_start = std::chrono::steady_clock::now();
      const double now = clock.elapsed();
      const Odometry odometry = detail::fresh_odometry(robot, safety, &record.odometry_age);
      if (odometry.distance > progress_distance + 1e-3) {
        progress_distance = odometry.distance;
        progress_time = now;
      } else if (now - progress_time > settings.stall_timeout) {
        result.stalled = true;
        break;
      }
      const std::optional<Pose2D> ground_truth =
          robot.locked([](RobotBackend& r) { return r.ground_truth(); });
      double distance =
          odometry.distance - start_distance - traversal_start + record.distance_correction;
      // The overshoot past the end carries over into the next traversal, as in the original.
      while (distance >= length && record.traversal < settings.traversals) {
        result.loops.push_back(loop_end(record.traversal, stepped ? &record : nullptr, length,
                                        distance, now - run_start, odometry.pose, ground_truth));
        stepped = false;  // a second end within one step (a path shorter than a step) has no last
        ++record.traversal;
        learner.next_traversal();
        traversal_start += length;
        distance -= length;
      }
      if (record.traversal >= settings.traversals) break;

      stepped = true;
      record.time = now - run_start;
      record.odometry = odometry.pose;
      record.ground_truth = ground_truth;
      record.map_index = 0;
      record.maps_compared = 0;
      record.features = record.matches = record.votes = 0;
      record.conclusive = record.camera_fresh = false;
      record.shift_px = record.bearing_rad = record.correction = 0.0;
      record.camera_age = 0.0;

      StepSnapshot snapshot;
      Features view;
      if (use_vision) {
        const CameraFrame frame =
            detail::current_frame(robot, safety, &record.camera_age, &record.camera_fresh);
        snapshot.image = frame.image;
        // A frame older than camera_timeout shows where the robot was, not where it is.
        if (record.camera_fresh) view = aligner.pipeline().extract(frame.image);
      }
      // Every mode localises; without vision there is no view, so the localiser keeps what it
      // knew. A map without local maps (only a profile-only repeat takes one) has none to pick.
      Localisation at;
      if (map.local_map_count() > 0) {
        at.map_index = map.nearest_local_map(distance);
        if (settings.localiser)
          at = settings.localiser->localise({distance - record.distance_correction, &map,
                                             record.camera_fresh ? &view : nullptr, &aligner,
                                             image_size, &local_maps});
      }
      distance += at.correction - record.distance_correction;
      record.distance_correction = at.correction;
      record.distance = distance;
      record.map_index = at.map_index;
      record.maps_compared = at.maps_compared;
      record.replay_pace = at.replay_pace;
      record.lateral = at.lateral;

      std::shared_ptr<const LocalMap> local_map;  // held for the step's observers
      AlignResult aligned;
      if (use_vision) {
        // An opened map reads the local maps ahead on its own thread, so the step finds them read.
        map.prefetch(distance);
        local_map = learner.taught(record.map_index);
        bool against_learned = false;
        if (record.camera_fresh) {
          // The localiser read its local maps from the learner too, so its alignment is this one.
          aligned = at.aligned ? std::move(*at.aligned)
                               : aligner.align(local_map->features, view, image_size);
          if (!aligned.vote.conclusive)
            if (auto with_learned = learner.with_learned(record.map_index)) {
              AlignResult second = aligner.align(with_learned->features, view, image_size);
              if (second.vote.conclusive) {
                aligned = std::move(second);
                local_map = std::move(with_learned);
                against_learned = true;
              }
            }
          snapshot.view = &view;
          snapshot.aligned = &aligned;
          learner.observe(record, view, aligned, against_learned);
          record.features = static_cast<int>(view.keypoints.size());
          record.matches = static_cast<int>(aligned.matches.size());
          record.votes = aligned.vote.support;
          record.conclusive = aligned.vote.conclusive;
          if (aligned.vote.conclusive) {
            record.shift_px = aligned.vote.shift_px;
            record.bearing_rad = bearing_from_shift(aligned.vote.shift_px, camera);
            double bearing = record.bearing_rad;
            if (at.lateral && settings.lateral_lookahead > 0.0)
              bearing -= std::atan(*at.lateral / settings.lateral_lookahead);
            record.correction = std::clamp(settings.gain * bearing, -settings.max_correction,
                                           settings.max_correction);
          }
        }
        snapshot.local_map = local_map.get();
      }

      const ProfileEntry& profile = map.profile_at(distance);
      const double pace = slowdown.pace(use_vision && !record.conclusive);
      const Velocity wanted =
          settings.mode == RepeatMode::VisionOnly
              ? Velocity{pace * settings.vision_only_speed, record.correction}
              : Velocity{pace * profile.linear,
                         pace * profile_angular(map, distance, profile, settings.control_period,
                                                record.replay_pace) +
                             record.correction};
      record.command = robot.command(wanted);
      record.overruns = clock.overruns();
      record.step_ms = std::chrono::duration<double, std::milli>(
                           std::chrono::steady_clock::now() - step_start).count();
      snapshot.record = &record;
      observers.step(snapshot);
      clock.step();
    }
    result.duration = clock.elapsed() - run_start;
    result.overruns = clock.overruns();
    learner.finish();
  } catch (...) {
    observers.stopped(record);
    throw;  // the guard stops the robot while this unwinds
  }
  observers.end(result.interrupted ? "interrupted" : result.stalled ? "stalled" : "finished");
  return result;
}

}  // namespace bearnav
