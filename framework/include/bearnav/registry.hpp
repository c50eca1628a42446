#pragma once
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/plugin.hpp"

namespace bearnav {

struct PluginInfo {
  std::string name;
  PluginKind kind = PluginKind::Feature;
  std::string version;
  std::string summary;
  nlohmann::json default_params;
  std::string default_params_text;  // as the plugin wrote it, with its comments
  // Parameters that may differ between teach and repeat (PluginDescriptor::tunable_params).
  std::vector<std::string> tunable_params;
  std::filesystem::path file;
};

// A file on the search path that looked like a plugin but could not be used, and why.
struct PluginProblem {
  std::filesystem::path file;
  std::string name;  // taken from the file name, so a config naming it gets the real reason
  std::string reason;
};

// Finds plugins on a search path (files named bearnav_<name>.so), loads each once, and creates
// objects from them. Every object created keeps its shared library loaded until it is destroyed,
// even if the registry goes away first.
class BEARNAV_API PluginRegistry {
 public:
  // The build tree's plugin folder, the install prefix's, then BEARNAV_PLUGIN_PATH (colon-separated).
  static std::vector<std::filesystem::path> default_search_path();

  // Directories are scanned; a file named directly must be a plugin. Earlier entries shadow later
  // ones with the same name.
  explicit PluginRegistry(const std::vector<std::filesystem::path>& search_path);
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
  // valid key) and calls its factory. ParamError pointers are relative to `params`.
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
