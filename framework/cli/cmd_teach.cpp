#include <iomanip>
#include <iostream>

#include "bearnav/engine.hpp"
#include "command.hpp"
#include "view_session.hpp"

namespace bearnav::cli {
namespace {

int teach_command(int argc, char** argv) {
  Args args("bearnav teach --config FILE --map DIR [--view [HOST:]PORT]",
            "Teaches a path: while the robot's operator drives, records the velocities by "
            "travelled distance and a local map of image features every map_spacing metres (and "
            "one where the operator ends the path) into a new map folder. Ctrl-C ends the teach "
            "and keeps what was recorded; the map is committed after every local map, so even a "
            "killed teach leaves a loadable map.");
  args.option("config", "FILE", "JSON config naming the robot, frontend and teach settings")
      .option("map", "DIR", "new map folder (must not exist or be empty)");
  ViewSession::add_options(args);
  if (!args.parse(argc, argv)) return 0;
  const Config config = Config::load(args.get("config"));
  const PluginRegistry registry = make_registry(config);
  RunHooks hooks;
  hooks.stop = stop_on_interrupt();
  hooks.on_status = [](const std::string& line) { std::cerr << line << std::endl; };
  ViewSession view(args, hooks.stop);
  if (view.active()) hooks.on_step = [&view](const StepSnapshot& snapshot) { view.on_step(snapshot); };
  view.begin_run("teach", nullptr);
  TeachResult result;
  try {
    result = teach_from_config(config, registry, args.get("map"), hooks);
  } catch (const std::exception& e) {
    view.fail(std::string("stopped: ") + e.what());
    throw;
  }
  std::cout << std::fixed << std::setprecision(2) << "taught " << result.path_length << " m in "
            << result.duration << " s: " << result.local_maps << " local maps, "
            << result.profile_entries << " profile entries -> " << args.get("map") << "\n";
  if (result.interrupted) std::cout << "teach interrupted; the map holds the path so far\n";
  if (result.timed_out)
    std::cout << "teach stopped after /teach/max_duration; the map holds the path so far\n";
  if (result.overruns > 0)
    std::cout << "control overruns: " << result.overruns << " periods missed\n";
  view.finish(result.interrupted ? "interrupted" : "finished");
  return 0;
}

}  // namespace

BEARNAV_COMMAND(teach, "teach", "teach a path: record the path profile and local maps",
                teach_command);

}  // namespace bearnav::cli
