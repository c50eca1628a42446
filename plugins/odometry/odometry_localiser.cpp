// The paper's localisation: the local map nearest the odometric distance, the distance as the
// odometry measures it. The repeat's convergence then rests on the heading correction alone.
#include "bearnav/localiser.hpp"

namespace {

class OdometryLocaliser final : public bearnav::Localiser {
 public:
  bearnav::Localisation localise(const bearnav::LocaliserInput& input) override {
    bearnav::Localisation at;
    at.map_index = input.map->nearest_local_map(input.distance);
    return at;
  }
  void reset() override {}
};

bearnav::Plugin* create(const nlohmann::json&) { return new OdometryLocaliser(); }

const bearnav::PluginDescriptor descriptor{
    bearnav::kPluginAbiVersion,
    "odometry",
    bearnav::PluginKind::Localiser,
    "1.0.0",
    "the paper's: the local map nearest the odometric distance, no distance correction",
    "{}",
    &create};

}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
