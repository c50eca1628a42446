#include "bearnav/config.hpp"

#include "bearnav/file_io.hpp"

#include <algorithm>

namespace fs = std::filesystem;

namespace bearnav {
namespace {

// Every key a config may hold, with its default. Plugin parameters ("params") are checked
// against each plugin's own defaults instead, once the plugin is known.
const char* const kDefaultConfig = R"json({
  "plugin_paths": [],
  // AGAST corners with BRIEF, as the original system: of the shipped frontends the fewest wrong
  // shifts on the shared seasonal pair sets (2.7 / 3.6 % against ORB's 17.6 / 18.8 %), the best
  // closed loop on the simulator's robustness matrix, and faster to extract than ORB (README)
  "feature": {
    "detector": {"name": "agast", "params": {}},
    "descriptor": {"name": "brief", "params": {}}
  },
  // No ratio test: under seasonal change a true match's second neighbour is nearly as close
  // (foliage, snow, facades), so Lowe's 0.7 discarded ~85% of true matches on the shared sets
  // and left half the pairs inconclusive; the histogram tolerates the extra false matches.
  // prune_vertical: candidates only within the voting's vertical limit (faster; changes estimates)
  "matching": {"ratio": 1.0, "cross_check": false, "prune_vertical": false},
  "voting": {"name": "histogram", "params": {}},
  // where along the path the repeat is: which local map to steer by and a distance correction;
  // "odometry" is the paper's (the odometric distance alone), "visual" also compares the view with
  // the neighbouring local maps; with AGAST+BRIEF the visual one is the better on 10 of the
  // robustness matrix's 12 rows, and from the paper's second offset it keeps the square at night
  // from diverging where the odometric one does not (README)
  "localiser": {"name": "visual", "params": {}},
  // the robot backend plugin that teach and repeat drive
  "robot": {"name": "sim", "params": {}},
  // map_spacing: metres between local maps; local_map_at_end: one more where the operator ends
  // the path (false: the paper's teach); control_period: s per step; max_duration: s of robot time
  "teach": {"map_spacing": 0.2, "local_map_at_end": true, "control_period": 0.1,
            "max_duration": 3600},
  // mode: profile+vision|profile|vision; gain: rad/s per rad of bearing; max_correction: rad/s;
  // lateral_lookahead: m; where the localiser measured how far beside the path the robot is, it
  // also steers toward the path, to meet it about this far ahead (0: by the vote alone, as the
  // paper; README "Steering toward the path");
  // max_*: limits every command is clamped to (m/s, rad/s, m/s^2, rad/s^2), 0: the robot's own;
  // inconclusive_streak: steps in a row without a conclusive vote after which the robot drives at
  // inconclusive_speed (a fraction of the profile's speed) until one is conclusive; 0: never
  // (10: a second at the default control period)
  "repeat": {"mode": "profile+vision", "gain": 1.0, "max_correction": 1.0,
             "lateral_lookahead": 0.3, "traversals": 1,
             "control_period": 0.1, "vision_only_speed": 0.3, "stall_timeout": 30,
             "inconclusive_streak": 10, "inconclusive_speed": 0.5,
             "max_linear": 0, "max_angular": 0, "max_linear_accel": 0, "max_angular_accel": 0,
             // Maps that learn (engine.hpp LearningSettings): a vote with min_support inliers
             // making min_confidence of the matches starts the tracked heading error; votes and
             // matches within agree_px of it agree; the track is dropped after lost_steps without
             // an agreeing vote; ratings within +-max_rating; learned features rated <=
             // retire_below leave (taught ones never do); a local map holds at most `capacity`
             // views' worth of features and gains at most max_added of a view's per visit.
             "learning": {"enabled": false, "min_support": 20, "min_confidence": 0.6,
                          "agree_px": 6, "lost_steps": 40, "max_rating": 10,
                          "retire_below": -3, "capacity": 2.0, "max_added": 0.25}},
  // Seconds. startup: wait for the first odometry and frame; sensor: odometry older than this
  // stops the robot; camera: an older frame is not aligned; camera_stop: an older frame stops the
  // robot; max_overrun_periods: a step this many control periods late stops a live robot.
  "safety": {"startup_timeout": 10, "sensor_timeout": 0.5, "camera_timeout": 0.5,
             "camera_stop_timeout": 2.0, "max_overrun_periods": 3},
  // thumbnail_width: px of the greyscale thumbnail per local map (0: none); fsync: crash-safe commits
  "map": {"thumbnail_width": 64, "fsync": true}
})json";

// Places where a plugin may be named by a bare string ("detector": "agast").
const std::vector<std::string> kPluginSpecPointers = {"/feature/detector", "/feature/descriptor",
                                                      "/voting", "/robot", "/localiser"};

std::string shown(const nlohmann::json& value) {
  std::string text = value.dump();
  return text.size() > 60 ? text.substr(0, 57) + "..." : text;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// Bare-string plugin names become {"name": ..., "params": {}}, and a detector named without a
// descriptor also describes, so `"feature": {"detector": "surf"}` means SURF+SURF.
nlohmann::json normalise_plugin_specs(nlohmann::json user) {
  if (!user.is_object()) return user;
  for (const auto& pointer : kPluginSpecPointers) {
    const nlohmann::json::json_pointer at(pointer);
    if (user.contains(at) && user[at].is_string())
      user[at] = {{"name", user[at]}, {"params", nlohmann::json::object()}};
  }
  const nlohmann::json::json_pointer detector("/feature/detector");
  const nlohmann::json::json_pointer descriptor("/feature/descriptor");
  if (user.contains(detector) && !user.contains(descriptor) && user["feature"].is_object())
    user[descriptor] = user[detector];
  return user;
}

}  // namespace

std::string join(const std::vector<std::string>& items, const std::string& separator) {
  std::string joined;
  for (const auto& item : items) joined += (joined.empty() ? "" : separator) + item;
  return joined;
}

std::string nearest(const std::string& word, const std::vector<std::string>& choices) {
  std::string best;
  size_t best_distance = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& choice : choices) {
    const size_t d = edit_distance(word, choice);
    if (d < best_distance) {
      best_distance = d;
      best = choice;
    }
  }
  return best;
}

nlohmann::json merge_checked(const nlohmann::json& defaults, const nlohmann::json& user,
                             const std::string& pointer,
                             const std::vector<std::string>& opaque_keys) {
  if (!user.is_object())
    throw ParamError(pointer.empty() ? "/" : pointer, "expected an object, got " + shown(user));
  nlohmann::json merged = defaults;
  for (const auto& [key, value] : user.items()) {
    const std::string here = pointer + "/" + key;
    if (!defaults.contains(key)) {
      std::vector<std::string> valid;
      for (const auto& item : defaults.items()) valid.push_back(item.key());
      std::string message = "unknown key";
      const std::string suggestion = nearest(key, valid);
      if (!suggestion.empty()) message += " (did you mean \"" + suggestion + "\"?)";
      message += valid.empty() ? "; this object takes no keys" : "; valid keys: " + join(valid);
      throw ParamError(here, message);
    }
    const bool opaque = std::find(opaque_keys.begin(), opaque_keys.end(), key) != opaque_keys.end();
    if (defaults[key].is_object() && !opaque)
      merged[key] = merge_checked(defaults[key], value, here, opaque_keys);
    else
      merged[key] = value;
  }
  return merged;
}

const nlohmann::json& Config::defaults() {
  static const nlohmann::json parsed =
      nlohmann::json::parse(kDefaultConfig, nullptr, true, /*ignore_comments=*/true);
  return parsed;
}

Config::Config(nlohmann::json merged, std::string origin, fs::path base_dir)
    : merged_(std::move(merged)), origin_(std::move(origin)), base_dir_(std::move(base_dir)) {}

Config Config::from_json(const nlohmann::json& user, const std::string& origin) {
  Config config(nlohmann::json(), origin, fs::current_path());
  config.merged_ = config.annotate(
      [&] { return merge_checked(defaults(), normalise_plugin_specs(user), "", {"params"}); });
  return config;
}

Config Config::builtin_default() { return from_json(nlohmann::json::object(), "built-in default"); }

Config Config::load(const fs::path& file) {
  const nlohmann::json user = read_json_file(file, "config file", /*allow_comments=*/true);
  if (!user.is_object())
    throw Error(file.string() + ": expected a JSON object at the top level, got " + shown(user));
  Config config = from_json(user, file.string());
  config.base_dir_ = file.parent_path().empty() ? fs::current_path() : file.parent_path();
  return config;
}

PluginSpec Config::plugin(const std::string& pointer) const {
  return annotate([&] {
    const Params spec(merged_.at(nlohmann::json::json_pointer(pointer)), pointer);
    const nlohmann::json& params = spec.raw("params");
    if (!params.is_object())
      throw ParamError(pointer + "/params", "expected an object, got " + shown(params));
    return PluginSpec{spec.string("name"), params, pointer};
  });
}

std::vector<PluginSpec> Config::plugins() const {
  std::vector<PluginSpec> specs;
  for (const auto& pointer : kPluginSpecPointers) specs.push_back(plugin(pointer));
  return specs;
}

Params Config::section(const std::string& pointer) const {
  const nlohmann::json::json_pointer at(pointer);
  if (!merged_.contains(at)) throw Error(origin_ + ": " + pointer + ": missing section");
  return Params(merged_.at(at), pointer);
}

std::vector<fs::path> Config::plugin_paths() const {
  return annotate([&] {
    const nlohmann::json& list = merged_.at("plugin_paths");
    if (!list.is_array())
      throw ParamError("/plugin_paths", "expected a list of folders, got " + shown(list));
    std::vector<fs::path> paths;
    for (size_t i = 0; i < list.size(); ++i) {
      if (!list[i].is_string())
        throw ParamError("/plugin_paths/" + std::to_string(i),
                         "expected a folder name, got " + shown(list[i]));
      const fs::path path(list[i].get<std::string>());
      paths.push_back(path.is_absolute() ? path : base_dir_ / path);
    }
    return paths;
  });
}

}  // namespace bearnav
