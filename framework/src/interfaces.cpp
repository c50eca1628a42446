// Out-of-line destructors give each interface a key function, so its vtable and type_info live in
// the framework library and are shared by every plugin (dynamic_cast works across objects).
#include "bearnav/error.hpp"
#include "bearnav/features.hpp"
#include "bearnav/localiser.hpp"
#include "bearnav/observer.hpp"
#include "bearnav/recorded_params.hpp"
#include "bearnav/robot.hpp"
#include "bearnav/voting.hpp"

namespace bearnav {

const char* to_string(PluginKind kind) {
  switch (kind) {
    case PluginKind::Feature: return "feature";
    case PluginKind::Voting: return "voting";
    case PluginKind::Robot: return "robot";
    case PluginKind::Localiser: return "localiser";
  }
  return "unknown";
}

Plugin::~Plugin() = default;
FeatureFrontend::~FeatureFrontend() = default;
VotingStrategy::~VotingStrategy() = default;
RobotBackend::~RobotBackend() = default;
Localiser::~Localiser() = default;

std::optional<double> Localiser::closes_at(const LocaliserInput&) { return std::nullopt; }
LocalMapSource::~LocalMapSource() = default;
StepObserver::~StepObserver() = default;
RecordsParams::~RecordsParams() = default;

void FeatureFrontend::detect(const cv::Mat&, std::vector<cv::KeyPoint>&) {
  throw Error("this feature plugin cannot detect keypoints; pair it with a detector");
}

void FeatureFrontend::compute(const cv::Mat&, std::vector<cv::KeyPoint>&, cv::Mat&) {
  throw Error("this feature plugin cannot describe keypoints; pair it with a descriptor");
}

void FeatureFrontend::detect_and_compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
                                         cv::Mat& descriptors) {
  detect(image, keypoints);
  compute(image, keypoints, descriptors);
}

DescriptorInfo FeatureFrontend::descriptor_info() const { return {}; }

}  // namespace bearnav
