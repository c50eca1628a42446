// A plugin as if compiled against OpenCV 4.5: its build record says so, and so does the manifest
// written from it. The registry must refuse it before its cv::Mat reaches this bearnav's OpenCV.
#include "bearnav/plugin.hpp"
#undef CV_VERSION
#define CV_VERSION "4.5.1"

namespace {
bearnav::Plugin* create(const nlohmann::json&) { return nullptr; }
const bearnav::PluginDescriptor descriptor{bearnav::kPluginAbiVersion, "old_opencv",
                                           bearnav::PluginKind::Voting, "1.0.0",
                                           "built against another OpenCV", "{}", &create};
}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
