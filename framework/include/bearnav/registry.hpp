#pragma once
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/plugin.hpp"

namespace bearnav {

// What a plugin's manifest says about it. Everything here is known without opening its shared
// object.
struct PluginInfo {
  std::string name;
  PluginKind kind = PluginKind::Feature;
  std::string version;
  std::string summary;
  nlohmann::json default_params;
  std::string default_params_text;  // as the plugin wrote it, with its comments
  std::vector<std::string> tunable_params;
  int abi_version = 0;
  std::string opencv_version;  // what the plugin was compiled against
  std::string json_version;
  std::filesystem::path file;
  // bearnav_<name>.json beside the file; empty when it has none and the description was read by
  // loading the file in a child process.
  std::filesystem::path manifest;
  // Files of the same name later on the search path; they are never used.
  std::vector<std::filesystem::path> shadowed;
};

// A file on the search path that looked like a plugin but cannot be used, and why.
struct PluginProblem {
  std::filesystem::path file;
  std::string name;  // taken from the file name, so a config naming it gets the real reason
  std::string reason;
};

// The manifest that describes `library`: bearnav_<name>.json beside bearnav_<name>.so.
BEARNAV_API std::filesystem::path plugin_manifest_path(const std::filesystem::path& library);

// Loads `library` in a child process (so a plugin that crashes or hangs while loading harms only
// that child), reads its descriptor and build information and returns them as a manifest.
// Throws Error saying why no manifest can be made (not a plugin, another plugin ABI, a crash).
// This is what the build writes beside every plugin, and what the registry does for a plugin
// that has no manifest.
BEARNAV_API nlohmann::json probe_plugin_manifest(const std::filesystem::path& library);

// Finds plugins on a search path (files named bearnav_<name>.so) and describes them from their
// manifests; a shared object is opened only when an object is created from it. Every object
// created keeps its shared library loaded until it is destroyed, even if the registry goes away
// first.
class BEARNAV_API PluginRegistry {
 public:
  using WarningHandler = std::function<void(const std::string&)>;

  // The plugin folder beside the framework library (the build tree's, the install prefix's or a
  // deployed bundle's), then BEARNAV_PLUGIN_PATH (colon-separated).
  static std::vector<std::filesystem::path> default_search_path();

  // Directories are scanned; a file named directly must be a plugin. Earlier entries shadow later
  // ones with the same name. Warnings (a shadowed plugin being used, a plugin without a manifest
  // being loaded) go to `warn`, by default to stderr.
  explicit PluginRegistry(const std::vector<std::filesystem::path>& search_path,
                          WarningHandler warn = {});
  ~PluginRegistry();
  PluginRegistry(PluginRegistry&&) noexcept;
  PluginRegistry& operator=(PluginRegistry&&) noexcept;

  const std::vector<PluginInfo>& plugins() const;
  const std::vector<PluginProblem>& problems() const;
  const std::vector<std::filesystem::path>& search_path() const;

  // Throws Error: unknown name (listing the installed plugins of that kind and the nearest name),
  // a plugin of another kind, or the recorded problem of a broken file with that name.
  const PluginInfo& find(const std::string& name, PluginKind kind) const;
  // The same, for a plugin of any kind.
  const PluginInfo& find(const std::string& name) const;

  // Merges `params` over the plugin's defaults (unknown keys are a ParamError naming the nearest
  // valid key), loads its shared object if this registry has not yet, and calls its factory.
  // ParamError pointers are relative to `params`; anything else the factory throws becomes an
  // Error.
  std::shared_ptr<Plugin> create(const std::string& name, PluginKind kind,
                                 const nlohmann::json& params) const;

  template <class Interface>
  std::shared_ptr<Interface> create_as(const std::string& name, PluginKind kind,
                                       const nlohmann::json& params) const {
    auto object = create(name, kind, params);
    auto typed = std::dynamic_pointer_cast<Interface>(object);
    if (!typed) throw_wrong_interface(name);
    return typed;
  }

 private:
  [[noreturn]] void throw_wrong_interface(const std::string& name) const;
  // The recorded problem of a broken file of that name, or the nearest installed names.
  [[noreturn]] void throw_not_found(const std::string& name,
                                    const std::optional<PluginKind>& kind) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bearnav
