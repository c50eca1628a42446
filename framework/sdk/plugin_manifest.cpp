// bearnav-plugin-manifest PLUGIN.so: writes the manifest bearnav_<name>.json beside a freshly
// built plugin, so that listing plugins and checking configs never open a shared object. The
// build runs it after linking each plugin (bearnav_add_plugin); the plugin is loaded in a child
// process, so a plugin that crashes while loading fails its own build step with the reason.
#include <unistd.h>

#include <fstream>
#include <iostream>

#include "bearnav/error.hpp"
#include "bearnav/registry.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 2 || std::string(argv[1]) == "--help") {
    std::cerr << "usage: bearnav-plugin-manifest PLUGIN.so\n"
                 "writes the plugin's manifest (bearnav_<name>.json) beside it\n";
    return argc == 2 ? 0 : 2;
  }
  const fs::path library = argv[1];
  try {
    const nlohmann::json manifest = bearnav::probe_plugin_manifest(library);
    const fs::path target = bearnav::plugin_manifest_path(library);
    const fs::path temp = target.string() + ".tmp" + std::to_string(::getpid());
    {
      std::ofstream out(temp);
      out << manifest.dump(2) << "\n";
      if (!out.flush()) throw bearnav::Error("cannot write " + temp.string());
    }
    fs::rename(temp, target);
  } catch (const std::exception& e) {
    std::cerr << "bearnav-plugin-manifest: " << library.string() << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}
