// ORB (Rublee et al. 2011) through OpenCV: oriented FAST keypoints on a scale pyramid, described
// by rotated BRIEF. Both halves are offered; detect_and_compute builds the pyramid only once,
// except when "upright" drops the orientation: a ground robot's camera does not roll, so steering
// the BRIEF pattern by each keypoint's intensity centroid only adds noise between seasons (at 1600
// features planetarium errors fell from 18.8% to 7.3% without it; configs/bench/frontends.json).
#include <opencv2/features2d.hpp>

#include "bearnav/features.hpp"
#include "bearnav/params.hpp"

namespace {

class OrbFrontend final : public bearnav::FeatureFrontend {
 public:
  OrbFrontend(cv::Ptr<cv::ORB> orb, bool upright) : orb_(std::move(orb)), upright_(upright) {}

  bool can_detect() const override { return true; }
  bool can_describe() const override { return true; }

  void detect(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints) override {
    orb_->detect(image, keypoints);
    if (upright_) {
      for (cv::KeyPoint& keypoint : keypoints) keypoint.angle = 0.0f;
    }
  }

  void compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
               cv::Mat& descriptors) override {
    orb_->compute(image, keypoints, descriptors);
  }

  void detect_and_compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
                          cv::Mat& descriptors) override {
    if (upright_) {
      // OpenCV's combined path orients every keypoint before describing it, so the angle can only
      // be cleared between the two halves; this builds the pyramid twice.
      detect(image, keypoints);
      compute(image, keypoints, descriptors);
      return;
    }
    orb_->detectAndCompute(image, cv::noArray(), keypoints, descriptors,
                           /*useProvidedKeypoints=*/false);
  }

  bearnav::DescriptorInfo descriptor_info() const override {
    return {cv::NORM_HAMMING, CV_8U, orb_->descriptorSize()};
  }

 private:
  cv::Ptr<cv::ORB> orb_;
  bool upright_;
};

bearnav::Plugin* create_orb(const nlohmann::json& values) {
  const bearnav::Params params(values);
  const int max_features = params.integer_in("max_features", 1, 1000000);
  // A factor of 1 would build a pyramid of identical levels; beyond 2 the levels skip scales.
  const double scale_factor = params.number_in("scale_factor", 1.01, 2.0);
  const int levels = params.integer_in("levels", 1, 32);
  const int edge_threshold = params.integer_in("edge_threshold", 0, 255);
  const int fast_threshold = params.integer_in("fast_threshold", 1, 255);
  const int patch_size = params.integer_in("patch_size", 2, 255);
  const auto score = params.one_of("score", {"harris", "fast"}) == "harris"
                         ? cv::ORB::HARRIS_SCORE
                         : cv::ORB::FAST_SCORE;
  const bool upright = params.boolean("upright");
  // WTA_K 2 keeps the descriptor comparable with the Hamming norm; first level 0 is the image.
  return new OrbFrontend(cv::ORB::create(max_features, static_cast<float>(scale_factor), levels,
                                         edge_threshold, /*firstLevel=*/0, /*WTA_K=*/2, score,
                                         patch_size, fast_threshold),
                         upright);
}

const bearnav::PluginDescriptor kOrbDescriptor{
    bearnav::kPluginAbiVersion,
    "orb",
    bearnav::PluginKind::Feature,
    "1.0.0",
    "ORB (OpenCV): oriented FAST keypoints on a scale pyramid with rotated BRIEF, Hamming norm",
    R"({
      "max_features": 500,
      "scale_factor": 1.2,
      "levels": 8,
      "edge_threshold": 31,
      "fast_threshold": 20,
      "patch_size": 31,
      "score": "harris",
      "upright": false  // true: every keypoint's angle is 0, so the BRIEF pattern is not rotated
    })",
    &create_orb,
    R"(["max_features", "fast_threshold", "edge_threshold", "score"])",
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(kOrbDescriptor)
