#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bearnav/error.hpp"
#include "bearnav/params.hpp"

namespace bearnav {

// A plugin named in the config: `"detector": "orb"` or `"detector": {"name": "orb", "params": {}}`.
struct PluginSpec {
  std::string name;
  nlohmann::json params = nlohmann::json::object();
  std::string pointer;  // JSON pointer of the spec in the config, for error messages
};

// The user's JSON (comments allowed) merged over the built-in defaults. Unknown keys anywhere
// except inside plugin "params" objects (which the plugin's own defaults check) are errors.
class BEARNAV_API Config {
 public:
  static Config load(const std::filesystem::path& file);
  static Config from_json(const nlohmann::json& user, const std::string& origin);
  static Config builtin_default();
  static const nlohmann::json& defaults();

  const nlohmann::json& json() const { return merged_; }
  // The file it came from, or a description such as "built-in default".
  const std::string& origin() const { return origin_; }

  PluginSpec plugin(const std::string& pointer) const;
  // Every plugin the config names (frontends, voting, robot, ...), in a fixed order.
  std::vector<PluginSpec> plugins() const;
  // Readers for a section, e.g. section("/matching").positive_number("ratio").
  Params section(const std::string& pointer) const;
  // plugin_paths, relative entries resolved against the config file's folder.
  std::vector<std::filesystem::path> plugin_paths() const;

  // Runs `work`, turning a ParamError (pointer relative to the config root) into an Error
  // "origin: /pointer: problem".
  template <class Work>
  auto annotate(Work&& work) const -> decltype(work()) {
    try {
      return work();
    } catch (const ParamError& e) {
      throw Error(origin_ + ": " + e.pointer() + ": " + e.problem());
    }
  }

 private:
  Config(nlohmann::json merged, std::string origin, std::filesystem::path base_dir);
  nlohmann::json merged_;
  std::string origin_;
  std::filesystem::path base_dir_;
};

// Deep-merges `user` over `defaults`; a key missing from `defaults` throws ParamError at
// pointer/key, suggesting the nearest valid key. Objects under keys named in `opaque_keys` are
// taken as they are.
BEARNAV_API nlohmann::json merge_checked(const nlohmann::json& defaults, const nlohmann::json& user,
                                         const std::string& pointer,
                                         const std::vector<std::string>& opaque_keys = {});

// "a, b, c": for the lists of valid choices that error messages name.
BEARNAV_API std::string join(const std::vector<std::string>& items,
                             const std::string& separator = ", ");

// The valid choice closest to `word` by edit distance, or "" when none is close.
BEARNAV_API std::string nearest(const std::string& word, const std::vector<std::string>& choices);

}  // namespace bearnav
