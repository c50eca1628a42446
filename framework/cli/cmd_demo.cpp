#include <chrono>
#include <iomanip>
#include <iostream>

#include "bearnav/engine.hpp"
#include "bearnav/evaluation.hpp"
#include "bearnav/image_io.hpp"
#include "command.hpp"
#include "view_session.hpp"

namespace bearnav::cli {
namespace {

namespace fs = std::filesystem;

// Experiment 3 of the paper on its 10 m oval. The robot is taught by an operator who drives the
// ideal oval (no random wheel slip while teaching, as a person steering by eye would), then
// displaced 1 m outwards and run with its own odometry noise, full random slip and more systematic
// slip than when it was taught (5 % instead of 2 %), so the profile alone would drift away.
nlohmann::json demo_config(int loops, const nlohmann::json& robot_params) {
  nlohmann::json params = robot_params;
  params["path"] = "oval";
  return {{"robot", {{"name", "sim"}, {"params", params}}},
          {"repeat", {{"traversals", loops}}},
          {"map", {{"fsync", false}}}};
}

void remove_previous_demo_map(const fs::path& map_dir) {
  if (fs::exists(map_dir / "manifest.json")) fs::remove_all(map_dir);
}

int demo_command(int argc, char** argv) {
  Args args("bearnav demo [--out DIR] [--loops N] [--view [HOST:]PORT]",
            "Teaches the simulated robot the paper's 10 m oval, displaces it 1 m from the start "
            "and repeats the path, printing the ground-truth position error after every loop and "
            "plotting the taught and repeated paths. Needs no files.");
  args.option("out", "DIR", "folder for the map, the plot and the CSV files", "bearnav-demo")
      .option("loops", "N", "traversals of the path", "5");
  ViewSession::add_options(args);
  if (!args.parse(argc, argv)) return 0;
  const int loops = args.get_int("loops");
  if (loops < 1) throw Error("--loops: expected an integer >= 1, got " + args.get("loops"));
  const fs::path out = args.get("out");
  const fs::path map_dir = out / "map";
  const std::atomic<bool>* stop = stop_on_interrupt();
  ViewSession view(args, stop);
  fs::create_directories(out);
  remove_previous_demo_map(map_dir);

  const auto started = std::chrono::steady_clock::now();
  const Config teach_config =
      Config::from_json(demo_config(loops, {{"odometry", {{"slip_noise", 0.0}}}}), "demo");
  const Config repeat_config = Config::from_json(
      demo_config(loops, {{"noise_seed", 2},
                          {"odometry", {{"slip", 0.05}}},
                          {"start_offset", {{"x", 0.0}, {"y", -1.0}}}}),
      "demo");
  const PluginRegistry registry = make_registry(teach_config);

  std::cout << "bearnav demo: teach the 10 m oval, then repeat it " << loops
            << " times starting 1 m off the path start (sim robot, frontend "
            << make_pipeline(teach_config, registry)->name() << ")\n";
  RunHooks hooks;
  hooks.stop = stop;
  if (view.active()) hooks.on_step = [&view](const StepSnapshot& snapshot) { view.on_step(snapshot); };
  view.begin_run("demo: teach", nullptr);
  TeachResult taught;
  try {
    taught = teach_from_config(teach_config, registry, map_dir, hooks);
  } catch (const std::exception& e) {
    view.fail(std::string("stopped: ") + e.what());
    throw;
  }
  const Map map = Map::load(map_dir);
  std::cout << std::fixed << std::setprecision(2) << "taught " << taught.path_length << " m: "
            << taught.local_maps << " local maps\n";

  view.begin_run("demo: repeat", &map);
  ClosedLoopRecord record;
  try {
    record = repeat_and_evaluate(repeat_config, registry, map, repeat_settings(repeat_config), hooks);
  } catch (const std::exception& e) {
    view.fail(std::string("stopped: ") + e.what());
    throw;
  }
  std::cout << std::setprecision(3);
  for (std::size_t loop = 0; loop < record.loop_errors.size(); ++loop)
    std::cout << (loop == 0 ? "start    " : "loop " + std::to_string(loop) + (loop < 10 ? "   " : "  "))
              << "position error " << record.loop_errors[loop].total() << " m\n";
  std::cout << "paper (10 m oval, indoor trial I): the error settles at about 0.07 m within two "
               "loops\n";

  const fs::path plot = out / "demo.png";
  const fs::path errors = out / "loop_errors.csv";
  const fs::path telemetry_file = out / "telemetry.csv";
  write_image_atomically(plot, plot_closed_loop(map, record, "bearnav demo (oval)"));
  write_loop_errors_csv(errors, record);
  TelemetryWriter telemetry(telemetry_file);
  for (const TelemetryRecord& step : record.steps) telemetry.write(step);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::cout << std::setprecision(1) << "plot:      " << plot.string() << "\n"
            << "csv:       " << errors.string() << ", " << telemetry_file.string() << "\n"
            << "map:       " << map_dir.string() << "\n"
            << "finished in " << seconds << " s\n" << std::flush;
  view.finish(record.result.interrupted ? "interrupted" : "finished");
  return record.result.interrupted ? 130 : 0;
}

}  // namespace

BEARNAV_COMMAND(demo, "demo", "teach and repeat the simulated oval; print the error per loop",
                demo_command);

}  // namespace bearnav::cli
