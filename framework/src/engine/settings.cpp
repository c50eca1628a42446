#include "bearnav/engine.hpp"

#include "bearnav/recorded_params.hpp"

namespace bearnav {
namespace {

const std::vector<std::pair<RepeatMode, std::string>>& mode_names() {
  static const std::vector<std::pair<RepeatMode, std::string>> names = {
      {RepeatMode::ProfileAndVision, "profile+vision"},
      {RepeatMode::ProfileOnly, "profile"},
      {RepeatMode::VisionOnly, "vision"}};
  return names;
}

std::vector<std::string> mode_choices() {
  std::vector<std::string> choices;
  for (const auto& [mode, name] : mode_names()) choices.push_back(name);
  return choices;
}

SafetySettings safety_settings(const Config& config) {
  const Params safety = config.section("/safety");
  SafetySettings settings;
  settings.startup_timeout = safety.positive_number("startup_timeout");
  settings.sensor_timeout = safety.positive_number("sensor_timeout");
  settings.camera_timeout = safety.positive_number("camera_timeout");
  settings.camera_stop_timeout = safety.number_in("camera_stop_timeout", settings.camera_timeout, 1e6);
  settings.max_overrun_periods = safety.integer_in("max_overrun_periods", 1, 1000);
  return settings;
}

LearningSettings learning_settings(const Config& config) {
  const Params learning = config.section("/repeat/learning");
  LearningSettings settings;
  settings.enabled = learning.boolean("enabled");
  settings.min_support = learning.integer_in("min_support", 1, 1000000);
  settings.min_confidence = learning.number_in("min_confidence", 0.0, 1.0);
  settings.max_rating = learning.positive_number("max_rating");
  settings.agree_px = learning.positive_number("agree_px");
  settings.lost_steps = learning.integer_in("lost_steps", 1, 1000000);
  settings.retire_below = learning.number_in("retire_below", -settings.max_rating, 0.0);
  settings.capacity = learning.number_in("capacity", 1.0, 100.0);
  settings.max_added = learning.number_in("max_added", 0.0, 100.0);
  settings.write.fsync = config.section("/map").boolean("fsync");
  return settings;
}

}  // namespace

RepeatMode parse_repeat_mode(const std::string& text) {
  for (const auto& [mode, name] : mode_names())
    if (name == text) return mode;
  throw Error("repeat mode \"" + text + "\": expected one of " + join(mode_choices()));
}

std::string to_string(RepeatMode mode) {
  for (const auto& [known, name] : mode_names())
    if (known == mode) return name;
  return "unknown";
}

TeachSettings teach_settings(const Config& config) {
  return config.annotate([&] {
    const Params teach = config.section("/teach");
    const Params map = config.section("/map");
    TeachSettings settings;
    settings.map_spacing = teach.positive_number("map_spacing");
    settings.local_map_at_end = teach.boolean("local_map_at_end");
    settings.control_period = teach.positive_number("control_period");
    settings.max_duration = teach.positive_number("max_duration");
    settings.thumbnail_width = map.integer_in("thumbnail_width", 0, 1024);
    settings.write.fsync = map.boolean("fsync");
    settings.safety = safety_settings(config);
    return settings;
  });
}

RepeatSettings repeat_settings(const Config& config) {
  return config.annotate([&] {
    const Params repeat = config.section("/repeat");
    RepeatSettings settings;
    settings.mode = parse_repeat_mode(repeat.one_of("mode", mode_choices()));
    settings.gain = repeat.non_negative_number("gain");
    settings.max_correction = repeat.positive_number("max_correction");
    settings.lateral_lookahead = repeat.non_negative_number("lateral_lookahead");
    settings.traversals = repeat.integer_in("traversals", 1, 1000000);
    settings.control_period = repeat.positive_number("control_period");
    settings.vision_only_speed = repeat.positive_number("vision_only_speed");
    settings.stall_timeout = repeat.positive_number("stall_timeout");
    settings.inconclusive_streak = repeat.integer_in("inconclusive_streak", 0, 1000000);
    settings.inconclusive_speed = repeat.number_in("inconclusive_speed", 0.05, 1.0);
    settings.learning = learning_settings(config);
    settings.safety = safety_settings(config);
    settings.safety.limits = {repeat.non_negative_number("max_linear"),
                              repeat.non_negative_number("max_angular"),
                              repeat.non_negative_number("max_linear_accel"),
                              repeat.non_negative_number("max_angular_accel")};
    return settings;
  });
}

std::shared_ptr<RobotBackend> make_robot(const Config& config, const PluginRegistry& registry) {
  return make_plugin_as<RobotBackend>(config, registry, "/robot", PluginKind::Robot);
}

std::shared_ptr<Localiser> make_localiser(const Config& config, const PluginRegistry& registry) {
  return make_plugin_as<Localiser>(config, registry, "/localiser", PluginKind::Localiser);
}

namespace {

// {"name", "version", "params", "tunable"}: the plugin at `pointer` as it runs, every parameter
// included, so that a later change of a plugin's defaults cannot hide a difference; a plugin that
// records its parameters otherwise (RecordsParams) says what to record.
nlohmann::json describe_plugin(const Config& config, const PluginRegistry& registry,
                               const std::string& pointer, const FeatureFrontend& plugin) {
  const PluginSpec spec = config.plugin(pointer);
  const PluginInfo& info = registry.find(spec.name, PluginKind::Feature);
  nlohmann::json params = merge_checked(info.default_params, spec.params, "");
  if (const auto* records = dynamic_cast<const RecordsParams*>(&plugin))
    params = records->recorded_params(std::move(params));
  return {{"name", spec.name},
          {"version", info.version},
          {"params", std::move(params)},
          {"tunable", info.tunable_params}};
}

}  // namespace

MapManifest describe_map(const Config& config, const PluginRegistry& registry,
                         const FeaturePipeline& pipeline, const CameraInfo& camera,
                         const TeachSettings& settings) {
  MapManifest manifest;
  manifest.frontend = pipeline.name();
  manifest.detector = describe_plugin(config, registry, "/feature/detector", pipeline.detector());
  manifest.descriptor =
      describe_plugin(config, registry, "/feature/descriptor", pipeline.descriptor());
  manifest.descriptor_info = pipeline.descriptor_info();
  manifest.camera = camera;
  manifest.map_spacing = settings.map_spacing;
  return manifest;
}

MapManifest describe_map(const Config& config, const PluginRegistry& registry,
                         const FeaturePipeline& pipeline, const RobotBackend& robot,
                         const TeachSettings& settings) {
  MapManifest manifest = describe_map(config, registry, pipeline, robot.camera_info(), settings);
  manifest.robot = config.json().at("robot");
  return manifest;
}

}  // namespace bearnav
