#include <iomanip>
#include <iostream>

#include "bearnav/map.hpp"
#include "command.hpp"

namespace bearnav::cli {
namespace {

std::string megabytes(std::uintmax_t bytes) {
  std::ostringstream text;
  text << std::fixed << std::setprecision(2) << bytes / 1e6 << " MB";
  return text.str();
}

int map_command(int argc, char** argv) {
  Args args("bearnav map info DIR",
            "Checks a taught map (version, sizes, every record's checksum) and describes it.");
  args.positional("ACTION", "info").positional("DIR", "map folder");
  if (!args.parse(argc, argv)) return 0;
  if (args.get("ACTION") != "info")
    throw Error("unknown action '" + args.get("ACTION") + "'; expected 'info'");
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

BEARNAV_COMMAND(map, "map", "inspect a taught map ('bearnav map info DIR')", map_command);

}  // namespace bearnav::cli
