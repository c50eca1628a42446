#include <iomanip>
#include <iostream>
#include <memory>

#include "bearnav/engine.hpp"
#include "bearnav/evaluation.hpp"
#include "command.hpp"

namespace bearnav::cli {
namespace {

int repeat_command(int argc, char** argv) {
  Args args("bearnav repeat --config FILE --map DIR [--traversals N] [--mode MODE] "
            "[--telemetry FILE]",
            "Repeats a taught path from where the robot stands: replays the path profile and "
            "corrects the heading from the shift between the local map and the current view.");
  args.option("config", "FILE", "JSON config naming the robot, frontend and repeat settings")
      .option("map", "DIR", "map folder written by 'bearnav teach'")
      .option("traversals", "N", "loops of the path (default: /repeat/traversals)")
      .option("mode", "MODE", "profile+vision, profile or vision (default: /repeat/mode)")
      .option("telemetry", "FILE", "per-step record, CSV for .csv, JSON lines otherwise");
  if (!args.parse(argc, argv)) return 0;
  const Config config = Config::load(args.get("config"));
  RepeatSettings settings = repeat_settings(config);
  if (args.has("traversals")) {
    settings.traversals = args.get_int("traversals");
    if (settings.traversals < 1)
      throw Error("--traversals: expected an integer >= 1, got " + args.get("traversals"));
  }
  if (args.has("mode")) settings.mode = parse_repeat_mode(args.get("mode"));
  const Map map = Map::load(args.get("map"));
  const PluginRegistry registry = make_registry(config);

  std::unique_ptr<TelemetryWriter> telemetry;
  if (args.has("telemetry")) telemetry = std::make_unique<TelemetryWriter>(args.get("telemetry"));
  std::vector<TelemetryRecord> steps;
  const RepeatResult result = repeat_from_config(
      config, registry, map, settings,
      [&](const TelemetryRecord& step) {
        if (telemetry) telemetry->write(step);
        steps.push_back(step);
      },
      stop_on_interrupt());

  std::cout << std::fixed << std::setprecision(3) << "repeated " << result.loops.size() << " of "
            << settings.traversals << " traversals of " << map.length() << " m ("
            << to_string(settings.mode) << ") in " << result.duration << " s\n";
  const bool has_ground_truth = !steps.empty() && steps.front().ground_truth &&
                                !map.local_maps().empty() && map.local_maps().front().ground_truth;
  if (has_ground_truth) {
    const ClosedLoopRecord record = evaluate_closed_loop(map, std::move(steps), result);
    for (std::size_t loop = 0; loop < record.loop_errors.size(); ++loop)
      std::cout << (loop == 0 ? "start:  " : "loop " + std::to_string(loop) + ": ")
                << "error " << record.loop_errors[loop].total() << " m (longitudinal "
                << record.loop_errors[loop].longitudinal << ", lateral "
                << record.loop_errors[loop].lateral << ")\n";
  }
  if (result.interrupted) std::cout << "repeat interrupted\n";
  if (result.stalled)
    std::cout << "repeat stopped: no progress along the path for /repeat/stall_timeout s\n";
  if (telemetry) std::cout << "telemetry: " << args.get("telemetry") << "\n";
  return result.stalled ? 1 : 0;
}

}  // namespace

BEARNAV_COMMAND(repeat, "repeat", "repeat a taught path: profile + visual heading correction",
                repeat_command);

}  // namespace bearnav::cli
