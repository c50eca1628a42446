// SURF and upright SURF written for bearnav (see surf.hpp), as a detector and a descriptor.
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
      : options_(options),
        threshold_(options.hessian_threshold, max_features, kMinAdaptiveThreshold,
                   kMaxAdaptiveThreshold) {}

  bool can_detect() const override { return true; }
  bool can_describe() const override { return true; }

  void detect(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints) override {
    check_image(image);
    const bearnav::surf::IntegralImage integral(image);
    detect_oriented(integral, keypoints);
  }

  void compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
               cv::Mat& descriptors) override {
    check_image(image);
    const bearnav::surf::IntegralImage integral(image);
    describe(integral, keypoints, descriptors);
  }

  void detect_and_compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
                          cv::Mat& descriptors) override {
    check_image(image);
    const bearnav::surf::IntegralImage integral(image);
    detect_oriented(integral, keypoints);
    describe(integral, keypoints, descriptors);
  }

  bearnav::DescriptorInfo descriptor_info() const override {
    return {cv::NORM_L2, CV_32F, bearnav::surf::descriptor_length(options_.extended)};
  }

 private:
  static void check_image(const cv::Mat& image) {
    if (!image.empty() && image.type() != CV_8UC1)
      throw bearnav::Error("surf: expected an 8-bit greyscale image, got OpenCV type " +
                           std::to_string(image.type()));
  }

  void detect_oriented(const bearnav::surf::IntegralImage& integral,
                       std::vector<cv::KeyPoint>& keypoints) {
    keypoints = bearnav::surf::detect(integral, options_, threshold_.threshold());
    // Trimming before orientation spares the work on keypoints that would be dropped.
    threshold_.update_and_trim(keypoints);
    if (!options_.upright)
      bearnav::surf::assign_orientations(integral, keypoints, options_.threads);
  }

  // Keypoints from another detector carry no SURF orientation (angle -1); they get one here.
  void describe(const bearnav::surf::IntegralImage& integral, std::vector<cv::KeyPoint>& keypoints,
                cv::Mat& descriptors) const {
    if (!options_.upright)
      bearnav::surf::assign_orientations(integral, keypoints, options_.threads);
    descriptors = bearnav::surf::describe(integral, keypoints, options_.upright,
                                          options_.extended, options_.threads);
  }

  bearnav::surf::Options options_;
  bearnav::AdaptiveThreshold threshold_;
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
  const int max_features = params.integer_in("max_features", 0, 1000000);
  return new SurfFrontend(options, max_features);
}

const bearnav::PluginDescriptor kSurfDescriptor{
    bearnav::kPluginAbiVersion,
    "surf",
    bearnav::PluginKind::Feature,
    "1.0.0",
    "SURF (Bay et al. 2008), optionally upright: box-filter Hessian keypoints with 64/128-value "
    "Haar descriptors, L2 norm",
    R"({
      "hessian_threshold": 100,
      "octaves": 4,
      "layers": 3,
      "upright": false,
      "extended": false,
      "max_features": 0,
      "threads": 1
    })",
    &create_surf,
    R"(["hessian_threshold", "octaves", "layers", "max_features", "threads"])",
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(kSurfDescriptor)
