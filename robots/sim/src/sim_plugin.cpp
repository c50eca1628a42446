#include "bearnav/plugin.hpp"
#include "sim_backend.hpp"

namespace {

bearnav::Plugin* create(const nlohmann::json& params) { return new bearnav::sim::SimBackend(params); }

const bearnav::PluginDescriptor descriptor{
    bearnav::kPluginAbiVersion,
    "sim",
    bearnav::PluginKind::Robot,
    "0.1.0",
    "simulated differential-drive robot with a rendered camera, odometry drift and a scripted "
    "operator that drives a shipped or inline path",
    bearnav::sim::kDefaultParams,
    &create,
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
