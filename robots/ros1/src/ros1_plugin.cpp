#include "bearnav/plugin.hpp"
#include "ros1_backend.hpp"

namespace {

bearnav::Plugin* create(const nlohmann::json& params) {
  return new bearnav::ros1::Ros1Backend(params);
}

const bearnav::PluginDescriptor descriptor{
    bearnav::kPluginAbiVersion,
    "ros1",
    bearnav::PluginKind::Robot,
    "0.1.0",
    "a live ROS 1 robot through roscpp (ROS_MASTER_URI): camera, odometry and teleop in, cmd_vel "
    "out",
    bearnav::ros1::default_params(),
    &create,
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
