#include "bearnav/engine.hpp"

namespace bearnav {

TeachResult teach_from_config(const Config& config, const PluginRegistry& registry,
                              const std::filesystem::path& map_dir, const RunHooks& hooks) {
  const TeachSettings settings = teach_settings(config);
  const std::shared_ptr<FeaturePipeline> pipeline = make_pipeline(config, registry);
  const std::shared_ptr<RobotBackend> robot = make_robot(config, registry);
  const bool existed = std::filesystem::exists(map_dir);
  MapWriter writer(map_dir, describe_map(config, registry, *pipeline, *robot, settings),
                   settings.write);
  // A teach that recorded nothing leaves nothing to keep, and its folder would only block the
  // next teach; one that recorded something keeps it (committed, not marked complete).
  const auto remove = [&] {
    std::error_code ignored;
    if (existed)
      for (const auto& entry : std::filesystem::directory_iterator(map_dir, ignored))
        std::filesystem::remove_all(entry.path(), ignored);
    else
      std::filesystem::remove_all(map_dir, ignored);
  };
  try {
    return teach(*robot, *pipeline, writer, settings, hooks);
  } catch (const NothingRecorded& e) {
    remove();
    throw NothingRecorded(std::string(e.what()) + "; " + map_dir.string() + " was removed");
  } catch (...) {
    if (writer.local_maps() == 0) remove();
    throw;
  }
}

RepeatResult repeat_from_config(const Config& config, const PluginRegistry& registry,
                                const Map& map, const RepeatSettings& settings,
                                const RunHooks& hooks) {
  const Aligner aligner = make_aligner(config, registry);
  const std::shared_ptr<RobotBackend> robot = make_robot(config, registry);
  if (settings.mode != RepeatMode::ProfileOnly) {
    map.check_compatible(aligner.pipeline());
    map.check_same_frontend(
        describe_map(config, registry, aligner.pipeline(), *robot, teach_settings(config)));
  }
  RepeatSettings with_localiser = settings;
  if (!with_localiser.localiser) with_localiser.localiser = make_localiser(config, registry);
  return repeat(*robot, aligner, map, with_localiser, hooks);
}

}  // namespace bearnav
