#include <iomanip>
#include <iostream>

#include "bearnav/bearnav2.hpp"
#include "bearnav/map.hpp"
#include "bearnav/pipeline.hpp"
#include "command.hpp"

namespace bearnav::cli {
namespace {

std::string megabytes(std::uintmax_t bytes) {
  std::ostringstream text;
  text << std::fixed << std::setprecision(2) << bytes / 1e6 << " MB";
  return text.str();
}

// argv[0] is "import".
int import_command(int argc, char** argv) {
  Args args("bearnav map import bearnav2 DIR --out MAP [--config C] [--hfov-deg D]",
            "Makes a bearnav map of a route another system taught. bearnav2: a BearNav2 map "
            "folder (<distance>.jpg images, params, test.bag with the recorded_actions velocity "
            "profile); a local map is made from each image with the config's frontend.");
  args.positional("FORMAT", "bearnav2")
      .positional("DIR", "the folder to import")
      .option("out", "MAP", "new map folder (must not exist or be empty)")
      .option("config", "C", "JSON config naming the frontend; the built-in default when absent")
      .option("hfov-deg", "D",
              "the camera's horizontal field of view in degrees (else the config's "
              "/robot/params/camera/hfov_deg)");
  if (!args.parse(argc, argv)) return 0;
  if (args.get("FORMAT") != "bearnav2")
    throw Error("import: unknown format '" + args.get("FORMAT") + "'; expected 'bearnav2'");
  const Config config = config_option(args);
  const PluginRegistry registry = make_registry(config);
  std::optional<double> hfov;
  if (args.has("hfov-deg")) hfov = args.get_number("hfov-deg");
  const Bearnav2Import result =
      import_bearnav2_map(args.get("DIR"), args.get("out"), config, registry, hfov);
  const Bearnav2Route& route = result.route;
  std::cout << std::fixed << std::setprecision(2) << "imported " << args.get("DIR") << ": "
            << result.local_maps << " local maps from " << route.images.front().distance
            << " to " << route.length() << " m; profile of " << result.profile_entries
            << " entries from " << route.bag_records << " bag records (to "
            << route.bag_end_distance << " m, the last entry holding to the end) -> " << args.get("out") << "\n";
  return 0;
}

int map_command(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "import") return import_command(argc - 1, argv + 1);
  Args args("bearnav map info DIR | bearnav map import bearnav2 DIR --out MAP",
            "info: checks a taught map (version, sizes, every record's checksum) and describes "
            "it. import: makes a map of a route another system taught (see 'bearnav map import "
            "--help').");
  args.positional("ACTION", "info or import").positional("DIR", "map folder");
  if (!args.parse(argc, argv)) return 0;
  if (args.get("ACTION") != "info")
    throw Error("unknown action '" + args.get("ACTION") + "'; expected 'info' or 'import'");
  const MapSummary s = summarise(args.get("DIR"));
  const MapManifest& m = s.manifest;
  std::cout << std::fixed << std::setprecision(2);
  std::cout << "map:          " << args.get("DIR") << "\n"
            << "status:       "
            << (m.complete ? "complete" : "incomplete (the teach did not finish; the map holds "
                                          "what it had committed)")
            << "\n"
            << "created:      " << m.created << " (format version " << m.format_version << ")\n"
            << "path length:  " << m.path_length << " m\n"
            << "local maps:   " << s.local_maps << " (every " << m.map_spacing << " m)\n"
            << "features:     " << std::setprecision(1) << s.mean_features << " per map (min "
            << s.min_features << ", max " << s.max_features << ")\n"
            << "profile:      " << s.profile_entries << " entries\n"
            << "learned:      "
            << (s.learned_records == 0
                    ? std::string("nothing (no repeat has learned into this map)")
                    : std::to_string(s.learned_records) + " records: " +
                          std::to_string(s.learned_local_maps) + " local maps changed, " +
                          std::to_string(s.learned_features) + " features added, up to " +
                          std::to_string(s.learned_generations) + " updates per local map")
            << "\n"
            << "frontend:     " << m.frontend << " (detector "
            << m.detector.value("name", std::string("?")) << ", descriptor "
            << m.descriptor.value("name", std::string("?")) << ": "
            << descriptor_type_name(m.descriptor_info.type) << " x " << m.descriptor_info.length
            << ", " << norm_name(m.descriptor_info.norm) << ")\n"
            << "camera:       " << m.camera.width << "x" << m.camera.height << ", "
            << m.camera.horizontal_fov_rad * 180.0 / CV_PI << " deg horizontal field of view\n"
            << "robot:        " << m.robot.value("name", std::string("?")) << "\n"
            << "size on disk: " << megabytes(s.bytes_on_disk) << "\n";
  return 0;
}

}  // namespace

BEARNAV_COMMAND(map, "map", "inspect a map ('map info DIR') or import one ('map import bearnav2 DIR --out MAP')", map_command);

}  // namespace bearnav::cli
