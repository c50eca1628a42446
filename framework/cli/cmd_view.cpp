#include <chrono>
#include <iostream>
#include <thread>

#include "bearnav/engine.hpp"
#include "bearnav/view/view_server.hpp"
#include "command.hpp"

namespace bearnav::cli {
namespace {

int view_command(int argc, char** argv) {
  Args args("bearnav view DIR [--map MAP] [--view [HOST:]PORT]",
            "Serves the web view of teach and repeat over a finished run recorded with "
            "'bearnav repeat --record DIR', with a time slider. Ctrl-C ends it.");
  args.positional("DIR", "folder written by 'bearnav repeat --record'")
      .option("map", "MAP", "draw the taught path from this map instead of the recorded one")
      .option("view", "[HOST:]PORT", "where to serve (host 127.0.0.1 unless given)", "8080");
  if (!args.parse(argc, argv)) return 0;
  std::optional<nlohmann::json> taught;
  if (args.has("map")) taught = view::taught_path_json(Map::load(args.get("map")));
  view::ViewModel model(/*keep_all_steps=*/true);
  view::load_recording(args.get("DIR"), model, taught);
  const std::atomic<bool>* stop = stop_on_interrupt();
  view::ViewServer server(model, view::parse_endpoint(args.get("view")));
  std::cout << "view: " << server.url() << " serving " << model.steps() << " steps of "
            << args.get("DIR") << " until Ctrl-C" << std::endl;
  while (!stop->load()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  return 0;
}

}  // namespace

BEARNAV_COMMAND(view, "view", "serve the web view over a run recorded with 'repeat --record'",
                view_command);

}  // namespace bearnav::cli
