// AGAST corners (Mair et al. 2010) through OpenCV, with the threshold adapted from frame to frame
// so that the count settles near `max_features`, as the original teach-and-repeat system did: a
// fixed threshold yields thousands of corners on a sunny day and a handful at dusk.
#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>

#include "bearnav/adaptive_threshold.hpp"
#include "bearnav/features.hpp"
#include "bearnav/params.hpp"

namespace {

// AGAST compares grey levels, so its threshold lives in 1..255.
constexpr int kMinThreshold = 1;
constexpr int kMaxThreshold = 255;

class AgastDetector final : public bearnav::FeatureFrontend {
 public:
  AgastDetector(cv::Ptr<cv::AgastFeatureDetector> agast, bearnav::AdaptiveThreshold threshold,
                int border)
      : agast_(std::move(agast)),
        initial_threshold_(threshold),
        threshold_(threshold),
        configured_border_(border),
        border_(border) {}

  bool can_detect() const override { return true; }
  bool can_describe() const override { return false; }

  void detect(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints) override {
    agast_->setThreshold(static_cast<int>(std::lround(threshold_.threshold())));
    agast_->detect(image, keypoints);
    // Dropped before trimming to the target, so that the descriptor, which cannot describe corners
    // whose patch leaves the image, still receives max_features of them.
    cv::KeyPointsFilter::runByImageBorder(keypoints, image.size(), border_);
    threshold_.update_and_trim(keypoints);
  }

  // The descriptor's border widens the configured one, never narrows it.
  void set_detection_border(int pixels) override { border_ = std::max(configured_border_, pixels); }

  void reset() override { threshold_ = initial_threshold_; }

 private:
  cv::Ptr<cv::AgastFeatureDetector> agast_;
  bearnav::AdaptiveThreshold initial_threshold_;
  bearnav::AdaptiveThreshold threshold_;
  int configured_border_;
  int border_;
};

cv::AgastFeatureDetector::DetectorType detector_type(const bearnav::Params& params) {
  const std::string type =
      params.one_of("type", {"agast_5_8", "agast_7_12d", "agast_7_12s", "oast_9_16"});
  if (type == "agast_5_8") return cv::AgastFeatureDetector::AGAST_5_8;
  if (type == "agast_7_12d") return cv::AgastFeatureDetector::AGAST_7_12d;
  if (type == "agast_7_12s") return cv::AgastFeatureDetector::AGAST_7_12s;
  return cv::AgastFeatureDetector::OAST_9_16;
}

bearnav::Plugin* create_agast(const nlohmann::json& values) {
  const bearnav::Params params(values);
  const int threshold = params.integer_in("threshold", kMinThreshold, kMaxThreshold);
  const bool nonmax = params.boolean("nonmax");
  const auto type = detector_type(params);
  const int max_features = params.integer_in("max_features", 0, 1000000);
  const int border = params.integer_in("border", 0, 1000);
  return new AgastDetector(cv::AgastFeatureDetector::create(threshold, nonmax, type),
                           bearnav::AdaptiveThreshold(threshold, max_features, kMinThreshold,
                                                      kMaxThreshold),
                           border);
}

const bearnav::PluginDescriptor kAgastDescriptor{
    bearnav::kPluginAbiVersion,
    "agast",
    bearnav::PluginKind::Feature,
    "1.0.0",
    "AGAST corner detector (OpenCV) whose threshold adapts over frames towards max_features; "
    "detection only, pair it with a descriptor such as brief",
    R"({
      "threshold": 10,
      "nonmax": true,
      "type": "oast_9_16",
      "max_features": 500,
      "border": 28   // px; corners nearer the image edge are not reported (BRIEF needs 27)
    })",
    &create_agast,
    R"(["threshold", "nonmax", "type", "max_features", "border"])",
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(kAgastDescriptor)
