// A plugin whose static initialisation crashes, as one does when a driver library it links
// dereferences a device that is absent. It must take down only what loads it.
#include <csignal>

#include "bearnav/plugin.hpp"

namespace {
const int crash = [] {
  std::raise(SIGSEGV);
  return 0;
}();
bearnav::Plugin* create(const nlohmann::json&) { return nullptr; }
const bearnav::PluginDescriptor descriptor{bearnav::kPluginAbiVersion, "crash_at_load",
                                           bearnav::PluginKind::Voting, "1.0.0", "crashes", "{}",
                                           &create};
}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
