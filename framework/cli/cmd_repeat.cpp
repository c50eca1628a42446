#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>

#include "bearnav/engine.hpp"
#include "bearnav/evaluation.hpp"
#include "command.hpp"
#include "view_session.hpp"

namespace bearnav::cli {
namespace {

int repeat_command(int argc, char** argv) {
  Args args("bearnav repeat --config FILE --map DIR [--traversals N] [--mode MODE] "
            "[--telemetry FILE] [--record DIR] [--view [HOST:]PORT]",
            "Repeats a taught path from where the robot stands: replays the path profile and "
            "corrects the heading from the shift between the local map and the current view "
            "(with the visual localiser also toward the path where it measured the robot beside "
            "it, and each loop of a closed path ends where the path meets its start).");
  args.option("config", "FILE", "JSON config naming the robot, frontend and repeat settings")
      .option("map", "DIR", "map folder written by 'bearnav teach'")
      .option("traversals", "N", "loops of the path (default: /repeat/traversals)")
      .option("mode", "MODE", "profile+vision, profile or vision (default: /repeat/mode)")
      .option("telemetry", "FILE", "per-step record, CSV for .csv, JSON lines otherwise")
      .option("record", "DIR",
              "save per-step snapshots (image, matches, histogram, telemetry) for 'bearnav view DIR'");
  ViewSession::add_options(args);
  if (!args.parse(argc, argv)) return 0;
  const Config config = Config::load(args.get("config"));
  RepeatSettings settings = repeat_settings(config);
  if (args.has("traversals")) {
    settings.traversals = args.get_int("traversals");
    if (settings.traversals < 1)
      throw Error("--traversals: expected an integer >= 1, got " + args.get("traversals"));
  }
  if (args.has("mode")) settings.mode = parse_repeat_mode(args.get("mode"));
  // Opened, not loaded: the local maps are read around the robot, so memory does not grow with
  // the route (`bearnav map info` checks a whole map).
  const Map map = Map::open(args.get("map"));
  const PluginRegistry registry = make_registry(config);

  // Opened at the first step, so that a repeat refused before it starts (an incompatible map or
  // robot) leaves no header-only telemetry file.
  std::unique_ptr<TelemetryWriter> telemetry;
  // The loop errors need only the first step; the rest streams to the telemetry file.
  std::optional<TelemetryRecord> first_step;
  RunHooks hooks;
  hooks.stop = stop_on_interrupt();
  hooks.on_status = [](const std::string& line) { std::cerr << line << std::endl; };
  ViewSession view(args, hooks.stop);
  if (args.has("record")) view.record_to(args.get("record"));
  view.begin_run("repeat " + args.get("map"), &map);
  hooks.on_step = [&](const StepSnapshot& snapshot) {
    if (!telemetry && args.has("telemetry"))
      telemetry = std::make_unique<TelemetryWriter>(args.get("telemetry"));
    if (telemetry) telemetry->write(*snapshot.record);
    if (!first_step) first_step = *snapshot.record;
    view.on_step(snapshot);
  };
  RepeatResult result;
  try {
    result = repeat_from_config(config, registry, map, settings, hooks);
  } catch (const std::exception& e) {
    view.fail(std::string("stopped: ") + e.what());
    throw;
  }

  std::cout << std::fixed << std::setprecision(3) << "repeated " << result.loops.size() << " of "
            << settings.traversals << " traversals of " << map.length() << " m ("
            << to_string(settings.mode) << ") in " << result.duration << " s\n";
  const bool has_ground_truth = first_step && first_step->ground_truth &&
                                map.local_map_count() > 0 && map.local_map(0)->ground_truth;
  if (has_ground_truth) {
    const ClosedLoopRecord record = evaluate_closed_loop(map, {*first_step}, result);
    for (std::size_t loop = 0; loop < record.loop_errors.size(); ++loop)
      std::cout << (loop == 0 ? "start:  " : "loop " + std::to_string(loop) + ": ")
                << "error " << record.loop_errors[loop].total() << " m (longitudinal "
                << record.loop_errors[loop].longitudinal << ", lateral "
                << record.loop_errors[loop].lateral << ")\n";
  }
  if (result.interrupted) std::cout << "repeat interrupted\n";
  if (result.overruns > 0)
    std::cout << "control overruns: " << result.overruns << " periods missed\n";
  if (result.stalled)
    std::cout << "repeat stopped: no progress along the path for /repeat/stall_timeout s\n";
  if (telemetry) std::cout << "telemetry: " << args.get("telemetry") << "\n";
  if (args.has("record")) std::cout << "recording: " << args.get("record") << "\n";
  view.finish(result.interrupted ? "interrupted" : result.stalled ? "stalled" : "finished");
  return result.stalled ? 1 : 0;
}

}  // namespace

BEARNAV_COMMAND(repeat, "repeat", "repeat a taught path: profile + visual heading correction",
                repeat_command);

}  // namespace bearnav::cli
