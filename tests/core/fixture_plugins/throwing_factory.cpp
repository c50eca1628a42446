// A plugin whose factory fails the way a robot driver does when its device is absent.
#include <stdexcept>

#include "bearnav/plugin.hpp"

namespace {
bearnav::Plugin* create(const nlohmann::json&) {
  throw std::runtime_error("camera /dev/video9 not found");
}
const bearnav::PluginDescriptor descriptor{bearnav::kPluginAbiVersion, "throwing_factory",
                                           bearnav::PluginKind::Robot, "1.0.0", "always fails",
                                           "{}", &create};
}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
