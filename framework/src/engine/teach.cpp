#include <cmath>
#include <opencv2/imgproc.hpp>

#include "bearnav/engine.hpp"
#include "bearnav/image_io.hpp"
#include "control_clock.hpp"

namespace bearnav {
namespace {

cv::Mat make_thumbnail(const cv::Mat& image, int width) {
  if (width <= 0 || image.empty()) return {};
  const cv::Mat gray = to_gray(image);
  const int height = std::max(1, static_cast<int>(std::lround(double(gray.rows) * width / gray.cols)));
  cv::Mat thumbnail;
  cv::resize(gray, thumbnail, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return thumbnail;
}

bool same_velocity(const Velocity& a, const Velocity& b) {
  return a.linear == b.linear && a.angular == b.angular;
}

}  // namespace

TeachResult teach(RobotBackend& robot, const FeaturePipeline& pipeline, MapWriter& writer,
                  const TeachSettings& settings, const std::atomic<bool>* stop) {
  detail::ControlClock clock(robot, settings.control_period);
  const double start_distance = robot.odometry().distance;
  double next_map_distance = 0.0;
  std::optional<Velocity> recorded;
  TeachResult result;

  while (true) {
    if (stop && stop->load()) {
      result.interrupted = true;
      break;
    }
    if (clock.elapsed() >= settings.max_duration) {
      result.timed_out = true;
      break;
    }
    const std::optional<OperatorCommand> command = robot.operator_command();
    if (!command)
      throw Error("the robot backend has no operator to teach a path; use a backend that reports "
                  "operator commands (a joystick, or the simulator's scripted operator)");
    if (command->finished) break;

    const Odometry odometry = robot.odometry();
    const double distance = odometry.distance - start_distance;
    if (!recorded || !same_velocity(*recorded, command->velocity)) {
      writer.add_profile_entry({distance, command->velocity.linear, command->velocity.angular});
      recorded = command->velocity;
    }
    robot.command_velocity(command->velocity);

    if (distance >= next_map_distance) {
      const cv::Mat image = robot.camera_image();
      if (!image.empty()) {
        LocalMap local_map;
        local_map.distance = distance;
        local_map.odometry_pose = odometry.pose;
        local_map.ground_truth = robot.ground_truth();
        local_map.features = pipeline.extract(image);
        local_map.thumbnail = make_thumbnail(image, settings.thumbnail_width);
        writer.add_local_map(local_map);
        writer.commit(distance);
        // One image per step: when a step covers several spacings the missed places stay empty.
        next_map_distance =
            (std::floor(distance / settings.map_spacing + 1e-9) + 1.0) * settings.map_spacing;
      }
    }
    clock.step();
  }

  robot.command_velocity({});
  result.path_length = robot.odometry().distance - start_distance;
  writer.finish(result.path_length);
  result.duration = clock.elapsed();
  result.profile_entries = writer.profile_entries();
  result.local_maps = writer.local_maps();
  return result;
}

}  // namespace bearnav
