// A plugin whose factory throws something that is not a std::exception, as C libraries wrapped
// in C++ sometimes do.
#include "bearnav/plugin.hpp"

namespace {
struct DriverFault {
  int code;
};
bearnav::Plugin* create(const nlohmann::json&) { throw DriverFault{7}; }
const bearnav::PluginDescriptor descriptor{bearnav::kPluginAbiVersion, "foreign_exception",
                                           bearnav::PluginKind::Robot, "1.0.0",
                                           "throws a non-standard exception", "{}", &create};
}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
