#include "bearnav/engine.hpp"

namespace bearnav {

TeachResult teach_from_config(const Config& config, const PluginRegistry& registry,
                              const std::filesystem::path& map_dir,
                              const std::atomic<bool>* stop) {
  const TeachSettings settings = teach_settings(config);
  const std::shared_ptr<FeaturePipeline> pipeline = make_pipeline(config, registry);
  const std::shared_ptr<RobotBackend> robot = make_robot(config, registry);
  MapWriter writer(map_dir, describe_map(config, *pipeline, *robot, settings), settings.write);
  return teach(*robot, *pipeline, writer, settings, stop);
}

RepeatResult repeat_from_config(const Config& config, const PluginRegistry& registry,
                                const Map& map, const RepeatSettings& settings,
                                const TelemetryCallback& on_step, const std::atomic<bool>* stop) {
  const Aligner aligner = make_aligner(config, registry);
  if (settings.mode != RepeatMode::ProfileOnly) map.check_compatible(aligner.pipeline());
  const std::shared_ptr<RobotBackend> robot = make_robot(config, registry);
  return repeat(*robot, aligner, map, settings, on_step, stop);
}

}  // namespace bearnav
