#include "bearnav/plugin.hpp"
#include "replay_backend.hpp"

namespace {

bearnav::Plugin* create(const nlohmann::json& params) {
  return new bearnav::replay::ReplayBackend(params);
}

const bearnav::PluginDescriptor descriptor{
    bearnav::kPluginAbiVersion,
    "replay",
    bearnav::PluginKind::Robot,
    "0.1.0",
    "a simulated robot on a route recorded as images by distance (a BearNav2 map folder, or a "
    "bearnav map with full-width thumbnails): the nearest recorded image, shifted by the heading "
    "error",
    bearnav::replay::kDefaultParams,
    &create,
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
