// OpenCV contrib's SURF (xfeatures2d, non-free), so that bearnav's own SURF can be compared with it
// under the same parameter names.
#include <opencv2/xfeatures2d/nonfree.hpp>

#include "bearnav/error.hpp"
#include "bearnav/features.hpp"
#include "bearnav/params.hpp"

namespace {

class OpenCvSurfFrontend final : public bearnav::FeatureFrontend {
 public:
  explicit OpenCvSurfFrontend(cv::Ptr<cv::xfeatures2d::SURF> surf) : surf_(std::move(surf)) {}

  bool can_detect() const override { return true; }
  bool can_describe() const override { return true; }

  void detect(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints) override {
    surf_->detect(image, keypoints);
  }

  void compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
               cv::Mat& descriptors) override {
    surf_->compute(image, keypoints, descriptors);
  }

  void detect_and_compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
                          cv::Mat& descriptors) override {
    surf_->detectAndCompute(image, cv::noArray(), keypoints, descriptors,
                            /*useProvidedKeypoints=*/false);
  }

  bearnav::DescriptorInfo descriptor_info() const override {
    return {cv::NORM_L2, CV_32F, surf_->descriptorSize()};
  }

 private:
  cv::Ptr<cv::xfeatures2d::SURF> surf_;
};

bearnav::Plugin* create_opencv_surf(const nlohmann::json& values) {
  const bearnav::Params params(values);
  const double threshold = params.non_negative_number("hessian_threshold");
  // The same ranges as the plugin "surf", so that one config suits both.
  const int octaves = params.integer_in("octaves", 1, 6);
  const int layers = params.integer_in("layers", 3, 6);
  const bool extended = params.boolean("extended");
  const bool upright = params.boolean("upright");
  try {
    return new OpenCvSurfFrontend(
        cv::xfeatures2d::SURF::create(threshold, octaves, layers, extended, upright));
  } catch (const cv::Exception&) {
    // OpenCV raises this when it was built without OPENCV_ENABLE_NONFREE.
    throw bearnav::Error(
        "surf-opencv: this OpenCV has xfeatures2d but not its non-free SURF (build OpenCV with "
        "OPENCV_ENABLE_NONFREE=ON, or use the plugin \"surf\")");
  }
}

const bearnav::PluginDescriptor kOpenCvSurfDescriptor{
    bearnav::kPluginAbiVersion,
    "surf-opencv",
    bearnav::PluginKind::Feature,
    "1.0.0",
    "SURF from OpenCV contrib (xfeatures2d, non-free), for comparison with the plugin \"surf\"",
    R"({
      "hessian_threshold": 100,
      "octaves": 4,
      "layers": 3,
      "upright": false,
      "extended": false
    })",
    &create_opencv_surf,
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(kOpenCvSurfDescriptor)
