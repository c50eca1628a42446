#include "bearnav/plugin.hpp"
#include "ros2_backend.hpp"

namespace {

bearnav::Plugin* create(const nlohmann::json& params) {
  return new bearnav::ros2::Ros2Backend(params);
}

const bearnav::PluginDescriptor descriptor{
    bearnav::kPluginAbiVersion,
    "ros2",
    bearnav::PluginKind::Robot,
    "0.1.0",
    "a live ROS 2 robot over Cyclone DDS (no ROS install needed): camera image and odometry in, "
    "cmd_vel out, the operator's teleop twist while teaching",
    bearnav::ros2::default_params(),
    &create,
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
