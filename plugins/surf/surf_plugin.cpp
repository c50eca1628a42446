// SURF and upright SURF written for bearnav in OpenCV's conventions (see surf.hpp), as a detector
// and a descriptor.
#include <opencv2/features2d.hpp>

#include "bearnav/adaptive_threshold.hpp"
#include "bearnav/error.hpp"
#include "bearnav/features.hpp"
#include "bearnav/params.hpp"
#include "surf.hpp"

namespace {

// The adaptive threshold never falls to zero, where flat image noise would flood the detector,
// nor rises beyond any response an 8-bit image can produce.
constexpr double kMinAdaptiveThreshold = 1.0;
constexpr double kMaxAdaptiveThreshold = 1e7;

class SurfFrontend final : public bearnav::FeatureFrontend {
 public:
  SurfFrontend(const bearnav::surf::Options& options, int max_features)
      : options_(options), max_features_(max_features), extractor_(options) {
    reset();
  }

  bool can_detect() const override { return true; }
  bool can_describe() const override { return true; }

  void detect(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints) override {
    set_image(image);
    detect_oriented(image.size(), keypoints);
  }

  // Keypoints of another detector are oriented here (OpenCV's SURF does the same), and dropped
  // where no orientation sample fits the image.
  void compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
               cv::Mat& descriptors) override {
    set_image(image);
    extractor_.orient(keypoints);
    extractor_.describe(keypoints, descriptors);
  }

  void detect_and_compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
                          cv::Mat& descriptors) override {
    set_image(image);
    detect_oriented(image.size(), keypoints);
    extractor_.describe(keypoints, descriptors);
  }

  bearnav::DescriptorInfo descriptor_info() const override {
    return {cv::NORM_L2, CV_32F, bearnav::surf::descriptor_length(options_.extended)};
  }

  void set_detection_border(int pixels) override { border_ = pixels; }

  void reset() override {
    threshold_ = bearnav::AdaptiveThreshold(options_.hessian_threshold, max_features_,
                                            kMinAdaptiveThreshold, kMaxAdaptiveThreshold);
  }

 private:
  void set_image(const cv::Mat& image) {
    if (!image.empty() && image.type() != CV_8UC1)
      throw bearnav::Error("surf: expected an 8-bit greyscale image, got OpenCV type " +
                           std::to_string(image.type()));
    extractor_.set_image(image);
  }

  void detect_oriented(const cv::Size& size, std::vector<cv::KeyPoint>& keypoints) {
    extractor_.detect(threshold_.threshold(), keypoints);
    // Dropped before trimming to max_features, so that a descriptor that cannot describe them
    // still receives that many.
    if (border_ > 0) cv::KeyPointsFilter::runByImageBorder(keypoints, size, border_);
    // Trimming before orientation spares the work on keypoints that would be dropped.
    threshold_.update_and_trim(keypoints);
    extractor_.orient(keypoints);
  }

  bearnav::surf::Options options_;
  int max_features_;
  int border_ = 0;
  bearnav::surf::Extractor extractor_;
  bearnav::AdaptiveThreshold threshold_{0.0, 0, 0.0, 0.0};
};

bearnav::Plugin* create_surf(const nlohmann::json& values) {
  const bearnav::Params params(values);
  bearnav::surf::Options options;
  options.hessian_threshold = params.non_negative_number("hessian_threshold");
  // The largest filter, 2^(octaves - 1) * (9 + 6 * (layers + 1)) pixels wide, must keep its box
  // sums (times the 3 of the middle lobe) within 32-bit integers; 6 and 6 leave room for that
  // on filters 1632 pixels wide, wider than any robot camera image.
  options.octaves = params.integer_in("octaves", 1, 6);
  options.layers = params.integer_in("layers", 3, 6);
  options.upright = params.boolean("upright");
  options.extended = params.boolean("extended");
  options.threads = params.integer_in("threads", 1, 16);
  options.exact_windows = params.boolean("exact_windows");
  const int max_features = params.integer_in("max_features", 0, 1000000);
  return new SurfFrontend(options, max_features);
}

// 2.0.0: OpenCV's filters, grid, orientation and descriptor sampling; descriptors of 1.x differ,
// so maps made with it are refused.
const bearnav::PluginDescriptor kSurfDescriptor{
    bearnav::kPluginAbiVersion,
    "surf",
    bearnav::PluginKind::Feature,
    "2.0.0",
    "SURF (Bay et al. 2008) as OpenCV contrib computes it, optionally upright: box-filter Hessian "
    "keypoints with 64/128-value Haar descriptors, L2 norm",
    R"({
      "hessian_threshold": 100,
      "octaves": 4,
      "layers": 3,
      "upright": false,
      "extended": false,
      "max_features": 0,      // bearnav's addition: keep the strongest, adapting the threshold
      "threads": 1,           // chunks of work on OpenCV's thread pool
      "exact_windows": false  // true: sample descriptor windows of large keypoints pixel by
                              // pixel as OpenCV does (slower); false: on a pyramid level
    })",
    &create_surf,
    R"(["hessian_threshold", "octaves", "layers", "max_features", "threads"])",
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(kSurfDescriptor)
