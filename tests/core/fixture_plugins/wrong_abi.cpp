// A plugin built for a future ABI: the registry must refuse it without reading further.
#include "bearnav/plugin.hpp"

namespace {
bearnav::Plugin* create(const nlohmann::json&) { return nullptr; }
const bearnav::PluginDescriptor descriptor{bearnav::kPluginAbiVersion + 1, "wrong_abi",
                                           bearnav::PluginKind::Voting, "9.9.9", "from the future",
                                           "{}", &create};
}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
