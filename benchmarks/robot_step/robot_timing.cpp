// Time per control step of a robot backend driven as the teach loop drives it: read the
// operator, command, advance, grab a frame. The closed-loop demo takes one such step per control
// period, so this bounds how much of its budget the robot (for the simulator: rendering) takes.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "bearnav/cli_args.hpp"
#include "bearnav/error.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/robot.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Timing {
  double median_ms;
  double max_ms;
  int frames;
};

Timing time_steps(const bearnav::Config& config, int steps, double period) {
  const bearnav::PluginRegistry registry = bearnav::make_registry(config);
  auto robot = bearnav::make_plugin_as<bearnav::RobotBackend>(config, registry, "/robot",
                                                              bearnav::PluginKind::Robot);
  std::vector<double> times;
  for (int i = 0; i < steps; ++i) {
    const auto start = Clock::now();
    const auto command = robot->operator_command();
    if (!command || command->finished) break;
    robot->command_velocity(command->velocity);
    robot->advance(period);
    const cv::Mat frame = robot->camera_frame().image;
    times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    if (frame.empty()) throw bearnav::Error("the robot gave no camera frame");
  }
  if (times.empty()) throw bearnav::Error("the robot has no operator to drive it");
  std::sort(times.begin(), times.end());
  return {times[times.size() / 2], times.back(), static_cast<int>(times.size())};
}

}  // namespace

int main(int argc, char** argv) {
  bearnav::cli::Args args("bearnav robot-timing [--steps N] [--period S]",
                          "Times the teach loop's step on the sim robot under several appearance "
                          "and camera settings; prints median and maximum milliseconds per step.");
  args.option("steps", "N", "steps per case", "500").option("period", "S", "control period, s", "0.1");
  try {
    if (!args.parse(argc, argv)) return 0;
    const int steps = args.get_int("steps");
    const double period = args.get_number("period");
    const struct {
      const char* name;
      nlohmann::json params;
    } cases[] = {
        {"day 320x240", nlohmann::json::object()},
        {"noise 8, blur 1.5", {{"appearance", {{"noise", 8.0}, {"blur", 1.5}}}}},
        {"night", {{"appearance", {{"night", true}}}}},
        {"day 640x480", {{"camera", {{"width", 640}, {"height", 480}}}}},
    };
    std::printf("sim robot, oval, %d steps of %.2f s per case (operator, command, advance, frame)\n",
                steps, period);
    for (const auto& c : cases) {
      const auto config = bearnav::Config::from_json(
          {{"robot", {{"name", "sim"}, {"params", c.params}}}}, std::string("case ") + c.name);
      const Timing t = time_steps(config, steps, period);
      std::printf("  %-20s median %.2f ms/step, max %.2f ms (%d steps)\n", c.name, t.median_ms,
                  t.max_ms, t.frames);
    }
  } catch (const bearnav::Error& e) {
    std::fprintf(stderr, "bearnav robot-timing: %s\n", e.what());
    return 2;
  }
  return 0;
}
