#include <iomanip>
#include <iostream>
#include <sstream>

#include "bearnav/pipeline.hpp"
#include "command.hpp"

namespace bearnav::cli {
namespace {

// Plugins write their defaults as an indented raw string inside C++ code; print them flush left.
std::string dedented(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  size_t indent = std::string::npos;
  for (size_t i = 1; i < lines.size(); ++i) {
    const size_t first = lines[i].find_first_not_of(' ');
    if (first == std::string::npos) continue;
    // a closing brace sits one level left of the entries
    indent = std::min(indent, lines[i][first] == '}' ? first + 2 : first);
  }
  std::string out = lines.empty() ? "" : lines[0];
  for (size_t i = 1; i < lines.size(); ++i) {
    const size_t first = lines[i].find_first_not_of(' ');
    const size_t cut = std::min(first == std::string::npos ? lines[i].size() : first,
                                indent == std::string::npos ? 0 : indent - 2);
    out += "\n" + lines[i].substr(cut);
  }
  return out;
}

int plugins_command(int argc, char** argv) {
  Args args("bearnav plugins [show NAME] [--config FILE]",
            "Lists the plugins found on the search path (the build tree or install prefix, "
            "BEARNAV_PLUGIN_PATH, and the config's plugin_paths), or shows one plugin's summary "
            "and default parameters.");
  args.positional("action", "'show' to describe one plugin", false)
      .positional("name", "the plugin to show", false)
      .option("config", "FILE", "a config whose plugin_paths are searched first");
  if (!args.parse(argc, argv)) return 0;
  const Config config = config_option(args);
  const PluginRegistry registry = make_registry(config);

  if (args.has("action")) {
    if (args.get("action") != "show" || !args.has("name"))
      throw Error("expected 'bearnav plugins show NAME'");
    const PluginInfo& plugin = registry.find(args.get("name"));
    std::cout << plugin.name << " (" << to_string(plugin.kind) << " plugin, version "
              << plugin.version << ")\n"
              << plugin.summary << "\nfile: " << plugin.file.string() << "\nmanifest: "
              << (plugin.manifest.empty() ? std::string("none (described by loading the file)")
                                          : plugin.manifest.string())
              << "\nbuilt against: plugin ABI " << plugin.abi_version << ", OpenCV "
              << plugin.opencv_version << ", nlohmann-json " << plugin.json_version
              << "\nmay differ between teach and repeat: "
              << (plugin.tunable_params.empty() ? std::string("none") : join(plugin.tunable_params))
              << "\ndefault parameters:\n"
              << dedented(plugin.default_params_text) << "\n";
    for (const auto& file : plugin.shadowed)
      std::cout << "shadowed (never used): " << file.string() << "\n";
    return 0;
  }

  std::cout << std::left << std::setw(14) << "NAME" << std::setw(11) << "KIND" << std::setw(9)
            << "VERSION" << "FILE\n";
  for (const auto& plugin : registry.plugins())
    std::cout << std::setw(14) << plugin.name << std::setw(11) << to_string(plugin.kind)
              << std::setw(9) << plugin.version << plugin.file.string() << "\n";
  for (const auto& problem : registry.problems())
    std::cerr << "skipped " << problem.file.string() << ": " << problem.reason << "\n";
  for (const auto& plugin : registry.plugins()) {
    for (const auto& file : plugin.shadowed)
      std::cerr << "duplicate: plugin '" << plugin.name << "' is also " << file.string()
                << ", which is never used (" << plugin.file.string() << " comes first)\n";
    if (plugin.manifest.empty())
      std::cerr << "notice: " << plugin.file.string() << " has no manifest "
                << plugin_manifest_path(plugin.file).filename().string()
                << "; it was loaded in a child process to read its descriptor\n";
  }
  if (registry.plugins().empty()) {
    std::cerr << "no plugins found; searched:";
    for (const auto& p : registry.search_path()) std::cerr << " " << p.string();
    std::cerr << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

BEARNAV_COMMAND(plugins, "plugins", "list the installed plugins, or show one", plugins_command);

}  // namespace bearnav::cli
