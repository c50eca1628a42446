#include "bearnav/registry.hpp"

#include <algorithm>
#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <cstdlib>
#include <map>
#include <sstream>

#include "bearnav/config.hpp"
#include "bearnav/error.hpp"

namespace fs = std::filesystem;

namespace bearnav {
namespace {

constexpr const char* kFilePrefix = "bearnav_";
constexpr const char* kFileSuffix = ".so";

bool looks_like_plugin_file(const fs::path& file) {
  const std::string name = file.filename().string();
  return name.rfind(kFilePrefix, 0) == 0 && name.size() > std::string(kFileSuffix).size() &&
         name.compare(name.size() - 3, 3, kFileSuffix) == 0;
}

std::string name_from_file(const fs::path& file) {
  std::string name = file.filename().string();
  name = name.substr(std::string(kFilePrefix).size());
  return name.substr(0, name.size() - std::string(kFileSuffix).size());
}

bool valid_kind(PluginKind kind) {
  return kind == PluginKind::Feature || kind == PluginKind::Voting || kind == PluginKind::Robot;
}

std::vector<fs::path> split_path_list(const char* text) {
  std::vector<fs::path> paths;
  std::stringstream stream(text ? text : "");
  std::string entry;
  while (std::getline(stream, entry, ':'))
    if (!entry.empty()) paths.emplace_back(entry);
  return paths;
}

}  // namespace

struct PluginRegistry::Impl {
  std::vector<fs::path> search_path;
  std::vector<PluginInfo> plugins;
  std::vector<PluginProblem> problems;
  // Parallel to `plugins`: the loaded library and its descriptor (valid while the library is).
  std::vector<std::shared_ptr<boost::dll::shared_library>> libraries;
  std::vector<const PluginDescriptor*> descriptors;

  void add_problem(const fs::path& file, std::string reason) {
    problems.push_back({file, name_from_file(file), std::move(reason)});
  }

  void load(const fs::path& file) {
    // dlopen of a FIFO would wait for a writer forever.
    std::error_code error;
    if (!fs::is_regular_file(file, error)) {
      add_problem(file, "not a regular file; a plugin is a shared object (.so)");
      return;
    }
    auto library = std::make_shared<boost::dll::shared_library>();
    try {
      library->load(file, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
    } catch (const std::exception& e) {
      add_problem(file, std::string("cannot be loaded: ") + e.what());
      return;
    }
    if (!library->has(kPluginDescriptorSymbol)) {
      add_problem(file, std::string("not a bearnav plugin (it exports no ") +
                            kPluginDescriptorSymbol + "())");
      return;
    }
    const PluginDescriptor* descriptor =
        library->get<const PluginDescriptor*()>(kPluginDescriptorSymbol)();
    if (!descriptor) {
      add_problem(file, "its plugin descriptor is null");
      return;
    }
    if (descriptor->abi_version != kPluginAbiVersion) {
      add_problem(file, "built for plugin ABI " + std::to_string(descriptor->abi_version) +
                            ", this bearnav needs ABI " + std::to_string(kPluginAbiVersion) +
                            "; rebuild the plugin against this bearnav SDK");
      return;
    }
    if (!descriptor->name || !descriptor->create || !valid_kind(descriptor->kind)) {
      add_problem(file, "its plugin descriptor lacks a name, a kind or a factory");
      return;
    }
    nlohmann::json defaults = nlohmann::json::object();
    if (descriptor->default_params_json) {
      try {
        defaults = nlohmann::json::parse(descriptor->default_params_json, nullptr, true,
                                         /*ignore_comments=*/true);
      } catch (const std::exception& e) {
        add_problem(file, std::string("its default parameters are not valid JSON: ") + e.what());
        return;
      }
    }
    if (!defaults.is_object()) {
      add_problem(file, "its default parameters are not a JSON object");
      return;
    }
    std::vector<std::string> tunable;
    try {
      if (descriptor->tunable_params)
        tunable = nlohmann::json::parse(descriptor->tunable_params).get<std::vector<std::string>>();
    } catch (const std::exception& e) {
      add_problem(file, std::string("its tunable_params are not a JSON list of names: ") + e.what());
      return;
    }
    const std::string name = descriptor->name;
    auto same_name = [&](const PluginInfo& p) { return p.name == name; };
    if (std::any_of(plugins.begin(), plugins.end(), same_name)) return;  // shadowed, as on PATH
    plugins.push_back({name, descriptor->kind, descriptor->version ? descriptor->version : "",
                       descriptor->summary ? descriptor->summary : "", defaults,
                       descriptor->default_params_json ? descriptor->default_params_json : "{}",
                       tunable, file});
    libraries.push_back(library);
    descriptors.push_back(descriptor);
  }

  void scan(const fs::path& entry) {
    std::error_code error;
    if (fs::is_directory(entry, error)) {
      std::vector<fs::path> files;
      for (const auto& item : fs::directory_iterator(entry, error))
        if (looks_like_plugin_file(item.path())) files.push_back(item.path());
      std::sort(files.begin(), files.end());
      for (const auto& file : files) load(file);
    } else if (fs::exists(entry, error)) {
      load(entry);
    }
  }
};

std::vector<fs::path> PluginRegistry::default_search_path() {
  std::vector<fs::path> paths;
  // The framework library sits in lib/ both in the build tree and in an install prefix; plugins
  // sit beside it in lib/bearnav/plugins.
  paths.push_back(boost::dll::this_line_location().parent_path() / BEARNAV_PLUGIN_RELATIVE_DIR);
  for (auto& p : split_path_list(std::getenv("BEARNAV_PLUGIN_PATH"))) paths.push_back(p);
  return paths;
}

PluginRegistry::PluginRegistry(const std::vector<fs::path>& search_path)
    : impl_(std::make_unique<Impl>()) {
  impl_->search_path = search_path;
  for (const auto& entry : search_path) impl_->scan(entry);
}

PluginRegistry::~PluginRegistry() = default;
PluginRegistry::PluginRegistry(PluginRegistry&&) noexcept = default;
PluginRegistry& PluginRegistry::operator=(PluginRegistry&&) noexcept = default;

const std::vector<PluginInfo>& PluginRegistry::plugins() const { return impl_->plugins; }
const std::vector<PluginProblem>& PluginRegistry::problems() const { return impl_->problems; }
const std::vector<fs::path>& PluginRegistry::search_path() const { return impl_->search_path; }

const PluginInfo& PluginRegistry::find(const std::string& name, PluginKind kind) const {
  for (const auto& plugin : impl_->plugins) {
    if (plugin.name != name) continue;
    if (plugin.kind != kind)
      throw Error("plugin '" + name + "' (" + plugin.file.string() + ") is a " +
                  to_string(plugin.kind) + " plugin, not a " + to_string(kind) + " plugin");
    return plugin;
  }
  throw_not_found(name, kind);
}

const PluginInfo& PluginRegistry::find(const std::string& name) const {
  for (const auto& plugin : impl_->plugins)
    if (plugin.name == name) return plugin;
  throw_not_found(name, std::nullopt);
}

void PluginRegistry::throw_not_found(const std::string& name,
                                     const std::optional<PluginKind>& kind) const {
  for (const auto& problem : impl_->problems)
    if (problem.name == name)
      throw Error("plugin '" + name + "': " + problem.file.string() + ": " + problem.reason);

  std::vector<std::string> installed;
  for (const auto& plugin : impl_->plugins)
    if (!kind || plugin.kind == *kind) installed.push_back(plugin.name);
  std::string message = std::string("no ") + (kind ? std::string(to_string(*kind)) + " " : "") +
                        "plugin named '" + name + "'";
  const std::string suggestion = nearest(name, installed);
  if (!suggestion.empty()) message += " (did you mean '" + suggestion + "'?)";
  message += "; installed: " + (installed.empty() ? std::string("none") : join(installed));
  if (installed.empty()) {
    std::vector<std::string> searched;
    for (const auto& p : impl_->search_path) searched.push_back(p.string());
    message += " (searched " + join(searched, ":") + "; set BEARNAV_PLUGIN_PATH or plugin_paths)";
  }
  throw Error(message);
}

std::shared_ptr<Plugin> PluginRegistry::create(const std::string& name, PluginKind kind,
                                               const nlohmann::json& params) const {
  const PluginInfo& info = find(name, kind);
  const auto index = static_cast<size_t>(&info - impl_->plugins.data());
  const nlohmann::json merged = merge_checked(info.default_params, params, "");
  Plugin* raw = nullptr;
  try {
    raw = impl_->descriptors[index]->create(merged);
  } catch (const ParamError&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("plugin '" + name + "' failed to start: " + e.what());
  }
  if (!raw) throw Error("plugin '" + name + "' (" + info.file.string() + ") returned no object");
  // The deleter holds the library, so the plugin's code stays mapped while the object lives.
  std::shared_ptr<boost::dll::shared_library> library = impl_->libraries[index];
  return std::shared_ptr<Plugin>(raw, [library](Plugin* object) { delete object; });
}

void PluginRegistry::throw_wrong_interface(const std::string& name) const {
  throw Error("plugin '" + name + "' does not implement the interface its kind requires");
}

}  // namespace bearnav
