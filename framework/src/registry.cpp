#include "bearnav/registry.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <iostream>
#include <mutex>
#include <opencv2/core/utility.hpp>
#include <sstream>

#include "bearnav/config.hpp"
#include "bearnav/error.hpp"
#include "bearnav/params.hpp"

namespace fs = std::filesystem;

namespace bearnav {
namespace {

constexpr const char* kFilePrefix = "bearnav_";
constexpr const char* kFileSuffix = ".so";
constexpr int kManifestFormat = 1;
// A plugin whose static constructors take longer than this to load is reported as hanging.
constexpr int kProbeTimeoutMs = 10000;

const std::vector<PluginKind> kKinds = {PluginKind::Feature, PluginKind::Voting, PluginKind::Robot,
                                        PluginKind::Localiser};

bool looks_like_plugin_file(const fs::path& file) {
  const std::string name = file.filename().string();
  const std::string suffix = kFileSuffix;
  return name.rfind(kFilePrefix, 0) == 0 && name.size() > std::string(kFilePrefix).size() + suffix.size() &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string name_from_file(const fs::path& file) {
  std::string name = file.filename().string();
  if (!looks_like_plugin_file(file)) return name;
  name = name.substr(std::string(kFilePrefix).size());
  return name.substr(0, name.size() - std::string(kFileSuffix).size());
}

// Why `file` must not be opened, or "" for a regular file (symbolic links are followed).
std::string not_a_regular_file(const fs::path& file) {
  std::error_code error;
  switch (fs::status(file, error).type()) {
    case fs::file_type::regular: return "";
    case fs::file_type::directory: return "a directory";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::socket: return "a socket";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::not_found: return "missing or a broken symbolic link";
    default: return "not a regular file";
  }
}

std::string json_version_text(int major, int minor, int patch) {
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(patch);
}

// "4.6" of "4.6.0": types such as cv::Mat keep their layout within a minor series.
std::string major_minor(const std::string& version) {
  const auto first = version.find('.');
  if (first == std::string::npos) return version;
  return version.substr(0, version.find('.', first + 1));
}

std::string abi_mismatch(int abi) {
  return "built for plugin ABI " + std::to_string(abi) + ", this bearnav needs ABI " +
         std::to_string(kPluginAbiVersion) + "; rebuild the plugin against this bearnav SDK";
}

// Why a plugin with this description cannot be used by this bearnav, or "".
std::string incompatibility(const PluginInfo& info) {
  if (info.abi_version != kPluginAbiVersion) return abi_mismatch(info.abi_version);
  const std::string opencv = cv::getVersionString();
  if (major_minor(info.opencv_version) != major_minor(opencv))
    return "built against OpenCV " + info.opencv_version + ", this bearnav uses OpenCV " + opencv +
           " (cv::Mat crosses the plugin boundary, so the minor versions must match); rebuild the "
           "plugin against this bearnav SDK";
  const std::string json = json_version_text(NLOHMANN_JSON_VERSION_MAJOR,
                                             NLOHMANN_JSON_VERSION_MINOR,
                                             NLOHMANN_JSON_VERSION_PATCH);
  if (major_minor(info.json_version) != major_minor(json))
    return "built against nlohmann-json " + info.json_version + ", this bearnav uses " + json +
           " (its objects cross the plugin boundary, so the minor versions must match); rebuild "
           "the plugin against this bearnav SDK";
  return "";
}

nlohmann::json parse_json_text(const char* text, const std::string& what) {
  try {
    return nlohmann::json::parse(text, nullptr, true, /*ignore_comments=*/true);
  } catch (const std::exception& e) {
    throw Error(what + " are not valid JSON: " + e.what());
  }
}

// The manifest of a loaded plugin, from what it exports. Throws Error when there is nothing
// trustworthy to describe.
nlohmann::json describe(const PluginDescriptor* descriptor, const PluginBuild* build,
                        const fs::path& file) {
  if (!descriptor) throw Error("its plugin descriptor is null");
  // abi_version is the only field whose place is known before the ABI is.
  if (descriptor->abi_version != kPluginAbiVersion) throw Error(abi_mismatch(descriptor->abi_version));
  if (!build)
    throw Error(std::string("it exports no ") + kPluginBuildSymbol +
                "(); rebuild the plugin against this bearnav SDK");
  if (build->abi_version != kPluginAbiVersion) throw Error(abi_mismatch(build->abi_version));
  if (!descriptor->name || !descriptor->create ||
      std::find(kKinds.begin(), kKinds.end(), descriptor->kind) == kKinds.end())
    throw Error("its plugin descriptor lacks a name, a kind or a factory");
  const char* defaults_text = descriptor->default_params_json ? descriptor->default_params_json : "{}";
  if (!parse_json_text(defaults_text, "its default parameters").is_object())
    throw Error("its default parameters are not a JSON object");
  nlohmann::json tunable = nlohmann::json::array();
  if (descriptor->tunable_params) tunable = parse_json_text(descriptor->tunable_params, "its tunable_params");
  const bool strings = tunable.is_array() && std::all_of(tunable.begin(), tunable.end(),
                                                         [](const auto& v) { return v.is_string(); });
  if (!strings) throw Error("its tunable_params are not a JSON array of parameter names");
  return {{"manifest_format", kManifestFormat},
          {"name", descriptor->name},
          {"kind", to_string(descriptor->kind)},
          {"version", descriptor->version ? descriptor->version : ""},
          {"summary", descriptor->summary ? descriptor->summary : ""},
          {"abi_version", descriptor->abi_version},
          {"opencv_version", build->opencv_version ? build->opencv_version : ""},
          {"json_version", json_version_text(build->json_major, build->json_minor, build->json_patch)},
          {"default_params", defaults_text},
          {"tunable_params", tunable},
          {"library", file.filename().string()}};
}

std::shared_ptr<boost::dll::shared_library> open_library(const fs::path& file) {
  const std::string irregular = not_a_regular_file(file);
  if (!irregular.empty()) throw Error("not a regular file (" + irregular + ")");
  auto library = std::make_shared<boost::dll::shared_library>();
  try {
    library->load(file, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    throw Error(std::string("cannot be loaded: ") + e.what());
  }
  if (!library->has(kPluginDescriptorSymbol))
    throw Error(std::string("not a bearnav plugin (it exports no ") + kPluginDescriptorSymbol + "())");
  return library;
}

const PluginDescriptor* descriptor_of(const boost::dll::shared_library& library) {
  return library.get<const PluginDescriptor*()>(kPluginDescriptorSymbol)();
}

const PluginBuild* build_of(const boost::dll::shared_library& library) {
  return library.has(kPluginBuildSymbol)
             ? library.get<const PluginBuild*()>(kPluginBuildSymbol)()
             : nullptr;
}

// Reads what a manifest says; throws Error or ParamError (a field of the manifest) when it is
// malformed.
PluginInfo parse_manifest(const nlohmann::json& manifest, const fs::path& file) {
  const Params m(manifest);
  m.integer_in("manifest_format", kManifestFormat, kManifestFormat);
  PluginInfo info;
  info.name = m.string("name");
  const std::string kind = m.one_of("kind", {"feature", "voting", "robot", "localiser"});
  for (PluginKind k : kKinds)
    if (kind == to_string(k)) info.kind = k;
  info.version = m.string("version");
  info.summary = m.string("summary");
  info.abi_version = m.integer_in("abi_version", 0, 1 << 30);
  info.opencv_version = m.string("opencv_version");
  info.json_version = m.string("json_version");
  info.default_params_text = m.string("default_params");
  info.default_params = parse_json_text(info.default_params_text.c_str(), "its default parameters");
  if (!info.default_params.is_object()) throw ParamError("/default_params", "expected a JSON object");
  for (const auto& name : m.raw("tunable_params")) {
    if (!name.is_string()) throw ParamError("/tunable_params", "expected a list of parameter names");
    info.tunable_params.push_back(name.get<std::string>());
  }
  info.file = file;
  if (info.name != name_from_file(file))
    throw Error("it describes itself as plugin '" + info.name + "', so its file must be named " +
                kFilePrefix + info.name + kFileSuffix);
  return info;
}

void write_all(int fd, const std::string& text) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<size_t>(n);
  }
}

// Runs in the forked child: nothing it does may return to the caller.
[[noreturn]] void probe_in_child(const fs::path& file, int out_fd) {
  const rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);  // a plugin crashing here is reported, not dumped
  const int devnull = ::open("/dev/null", O_WRONLY);
  if (devnull >= 0) ::dup2(devnull, STDOUT_FILENO);  // what its constructors print is not ours
  nlohmann::json answer;
  try {
    const auto library = open_library(file);
    answer = describe(descriptor_of(*library), build_of(*library), file);
  } catch (const std::exception& e) {
    answer = {{"error", e.what()}};
  } catch (...) {
    answer = {{"error", "threw an exception that is not a std::exception while being loaded"}};
  }
  write_all(out_fd, answer.dump());
  ::_exit(0);
}

std::string read_child_answer(int fd, pid_t child) {
  std::string text;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kProbeTimeoutMs);
  char buffer[4096];
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    pollfd poll_fd{fd, POLLIN, 0};
    const int ready = left.count() > 0 ? ::poll(&poll_fd, 1, static_cast<int>(left.count())) : 0;
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) {
      ::kill(child, SIGKILL);
      throw Error("did not finish loading within " + std::to_string(kProbeTimeoutMs / 1000) +
                  " s (a static constructor that waits?)");
    }
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return text;
    text.append(buffer, static_cast<size_t>(n));
  }
}

int wait_for(pid_t child) {
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

std::vector<fs::path> split_path_list(const char* text) {
  std::vector<fs::path> paths;
  std::stringstream stream(text ? text : "");
  std::string entry;
  while (std::getline(stream, entry, ':'))
    if (!entry.empty()) paths.emplace_back(entry);
  return paths;
}

std::string listed(const std::vector<fs::path>& files) {
  std::vector<std::string> texts;
  for (const auto& f : files) texts.push_back(f.string());
  return join(texts);
}

void warn_on_stderr(const std::string& message) {
  std::cerr << "bearnav: warning: " << message << "\n";
}

}  // namespace

fs::path plugin_manifest_path(const fs::path& library) {
  fs::path manifest = library;
  return manifest.replace_extension(".json");
}

nlohmann::json probe_plugin_manifest(const fs::path& library) {
  const std::string irregular = not_a_regular_file(library);
  if (!irregular.empty()) throw Error("not a regular file (" + irregular + ")");
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw Error(std::string("cannot create a pipe: ") + std::strerror(errno));
  const pid_t child = ::fork();
  if (child < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw Error(std::string("cannot fork to load it: ") + std::strerror(errno));
  }
  if (child == 0) {
    ::close(fds[0]);
    probe_in_child(library, fds[1]);
  }
  ::close(fds[1]);
  std::string answer;
  try {
    answer = read_child_answer(fds[0], child);
  } catch (...) {
    ::close(fds[0]);
    wait_for(child);
    throw;
  }
  ::close(fds[0]);
  const int status = wait_for(child);
  if (WIFSIGNALED(status))
    throw Error("crashed while being loaded (signal " + std::to_string(WTERMSIG(status)) + ", " +
                ::strsignal(WTERMSIG(status)) + ")");
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
    throw Error("exited with status " + std::to_string(WEXITSTATUS(status)) + " while being loaded");
  nlohmann::json manifest = nlohmann::json::parse(answer, nullptr, /*allow_exceptions=*/false);
  if (!manifest.is_object()) throw Error("ended the process while being loaded");
  if (manifest.contains("error")) throw Error(manifest["error"].get<std::string>());
  return manifest;
}

struct PluginRegistry::Impl {
  struct Loaded {
    std::shared_ptr<boost::dll::shared_library> library;
    const PluginDescriptor* descriptor = nullptr;  // valid while the library is loaded
  };

  std::vector<fs::path> search_path;
  std::vector<PluginInfo> plugins;
  std::vector<PluginProblem> problems;
  WarningHandler warn;
  // Parallel to `plugins`; filled when a plugin is first created from.
  std::vector<Loaded> loaded;
  std::mutex load_mutex;

  void add_problem(const fs::path& file, std::string reason) {
    problems.push_back({file, name_from_file(file), std::move(reason)});
  }

  // The manifest beside `file`, or the one its probe writes; throws Error with the reason.
  nlohmann::json manifest_for(const fs::path& file, fs::path* manifest_file) {
    const fs::path manifest = plugin_manifest_path(file);
    std::error_code error;
    if (!fs::exists(fs::symlink_status(manifest, error))) return probe_plugin_manifest(file);
    const std::string irregular = not_a_regular_file(manifest);
    if (!irregular.empty()) throw Error("its manifest " + manifest.string() + " is not a regular file (" + irregular + ")");
    std::ifstream in(manifest);
    nlohmann::json parsed = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
    if (parsed.is_discarded()) throw Error("its manifest " + manifest.string() + " is not valid JSON");
    *manifest_file = manifest;
    return parsed;
  }

  void consider(const fs::path& file) {
    const std::string name = name_from_file(file);
    for (auto& plugin : plugins)
      if (plugin.name == name) {
        plugin.shadowed.push_back(file);  // shadowed, as on PATH; never opened
        return;
      }
    if (!looks_like_plugin_file(file)) {
      add_problem(file, std::string("a plugin's file is named ") + kFilePrefix + "<name>" + kFileSuffix);
      return;
    }
    const std::string irregular = not_a_regular_file(file);
    if (!irregular.empty()) {
      add_problem(file, "not a regular file; a plugin is a shared object (.so), this is " +
                            irregular + ", never opened");
      return;
    }
    fs::path manifest_file;
    PluginInfo info;
    try {
      info = parse_manifest(manifest_for(file, &manifest_file), file);
    } catch (const ParamError& e) {
      add_problem(file, "its manifest " + manifest_file.string() + ": " + e.pointer() + ": " + e.problem());
      return;
    } catch (const Error& e) {
      add_problem(file, e.what());
      return;
    }
    const std::string refused = incompatibility(info);
    if (!refused.empty()) {
      add_problem(file, refused);
      return;
    }
    info.manifest = manifest_file;
    for (const auto& problem : problems)
      if (problem.name == name) info.shadowed.push_back(problem.file);
    plugins.push_back(std::move(info));
    loaded.emplace_back();
  }

  void scan(const fs::path& entry) {
    std::error_code error;
    if (fs::is_directory(entry, error)) {
      std::vector<fs::path> files;
      for (const auto& item : fs::directory_iterator(entry, error))
        if (looks_like_plugin_file(item.path())) files.push_back(item.path());
      std::sort(files.begin(), files.end());
      for (const auto& file : files) consider(file);
    } else if (fs::exists(fs::symlink_status(entry, error))) {
      consider(entry);
    }
  }

  // Opens the plugin's shared object the first time it is needed and checks that it is what its
  // manifest said.
  const Loaded& load(size_t index) {
    std::lock_guard<std::mutex> lock(load_mutex);
    Loaded& slot = loaded[index];
    if (slot.library) return slot;
    const PluginInfo& info = plugins[index];
    const std::string where = "plugin '" + info.name + "': " + info.file.string() + ": ";
    if (!info.shadowed.empty())
      warn("plugin '" + info.name + "' is found more than once on the search path; using " +
           info.file.string() + ", ignoring " + listed(info.shadowed));
    if (info.manifest.empty())
      warn("plugin '" + info.name + "' (" + info.file.string() + ") has no manifest " +
           plugin_manifest_path(info.file).filename().string() +
           "; it is loaded to read its descriptor (rebuild it with this bearnav's SDK to ship one)");
    std::shared_ptr<boost::dll::shared_library> library;
    PluginInfo actual;
    try {
      library = open_library(info.file);
      actual = parse_manifest(describe(descriptor_of(*library), build_of(*library), info.file), info.file);
    } catch (const Error& e) {
      throw Error(where + e.what());
    }
    const std::string refused = incompatibility(actual);
    if (!refused.empty()) throw Error(where + refused);
    if (actual.kind != info.kind || actual.version != info.version ||
        actual.default_params_text != info.default_params_text)
      throw Error(where + "the library is not what its manifest " + info.manifest.string() +
                  " describes (version " + actual.version + ", " + to_string(actual.kind) +
                  " plugin); rebuild the plugin so that its manifest is written again");
    slot.library = library;
    slot.descriptor = descriptor_of(*library);
    return slot;
  }
};

std::vector<fs::path> PluginRegistry::default_search_path() {
  std::vector<fs::path> paths;
  // The framework library sits in lib/ in the build tree, an install prefix and a deployed
  // bundle alike; plugins sit beside it in lib/bearnav/plugins.
  paths.push_back((boost::dll::this_line_location().parent_path() / BEARNAV_PLUGIN_RELATIVE_DIR)
                      .lexically_normal());
  for (auto& p : split_path_list(std::getenv("BEARNAV_PLUGIN_PATH"))) paths.push_back(p);
  return paths;
}

PluginRegistry::PluginRegistry(const std::vector<fs::path>& search_path, WarningHandler warn)
    : impl_(std::make_unique<Impl>()) {
  impl_->search_path = search_path;
  impl_->warn = warn ? std::move(warn) : WarningHandler(warn_on_stderr);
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
  const nlohmann::json merged = merge_checked(info.default_params, params, "");
  const Impl::Loaded& loaded = impl_->load(static_cast<size_t>(&info - impl_->plugins.data()));
  Plugin* raw = nullptr;
  try {
    raw = loaded.descriptor->create(merged);
  } catch (const ParamError&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("plugin '" + name + "' failed to start: " + e.what());
  } catch (...) {
    throw Error("plugin '" + name + "' failed to start: its factory threw an exception that is "
                "not a std::exception");
  }
  if (!raw) throw Error("plugin '" + name + "' (" + info.file.string() + ") returned no object");
  // The deleter holds the library, so the plugin's code stays mapped while the object lives.
  std::shared_ptr<boost::dll::shared_library> library = loaded.library;
  return std::shared_ptr<Plugin>(raw, [library](Plugin* object) { delete object; });
}

void PluginRegistry::throw_wrong_interface(const std::string& name) const {
  throw Error("plugin '" + name + "' does not implement the interface its kind requires");
}

}  // namespace bearnav
