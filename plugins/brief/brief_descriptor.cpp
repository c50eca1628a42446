// BRIEF (Calonder, Lepetit, Strecha and Fua, ECCV 2010), written here because Debian's OpenCV has
// no xfeatures2d. Each bit compares the smoothed intensity at two points of a fixed pseudo-random
// pattern around the keypoint. The pattern is not rotated with the keypoint: BRIEF is upright,
// which suits teach and repeat, where the camera keeps its roll, and is more discriminative than
// its steered variants.
#include <algorithm>
#include <array>
#include <opencv2/imgproc.hpp>
#include <string>

#include "bearnav/error.hpp"
#include "bearnav/features.hpp"
#include "bearnav/params.hpp"
#include "brief_pattern.hpp"

namespace {

using bearnav::brief::IntensityTest;

class BriefDescriptor final : public bearnav::FeatureFrontend {
 public:
  BriefDescriptor(int bytes, int patch_size, int smoothing_size)
      : bytes_(bytes),
        smoothing_half_(smoothing_size / 2),
        border_(bearnav::brief::pattern_radius(patch_size) + smoothing_size / 2),
        pattern_(bearnav::brief::gaussian_test_pattern(bytes * 8, patch_size)) {}

  bool can_detect() const override { return false; }
  bool can_describe() const override { return true; }

  void compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
               cv::Mat& descriptors) override {
    CV_Assert(image.type() == CV_8UC1);
    drop_keypoints_near_border(image.size(), keypoints);
    descriptors.create(static_cast<int>(keypoints.size()), bytes_, CV_8U);
    if (keypoints.empty()) return;
    // The paper smooths with a Gaussian before the tests; a box of the same size is what this
    // plugin has always used. The box sums of every pixel are computed once (exact integers, at
    // most 31 x 31 x 255), so a test reads two of them instead of summing two boxes from an
    // integral image at eight scattered reads: half the extraction time of AGAST+BRIEF at 1600
    // features. Keypoints lie at least `border_` inside the image, so no box a test reads
    // reaches past the image and the border rule of the filter never matters.
    cv::Mat sums;
    cv::boxFilter(image, sums, CV_32S, cv::Size(2 * smoothing_half_ + 1, 2 * smoothing_half_ + 1),
                  cv::Point(-1, -1), /*normalize=*/false, cv::BORDER_REPLICATE);
    describe(sums, keypoints, descriptors);
  }

  bearnav::DescriptorInfo descriptor_info() const override {
    return {cv::NORM_HAMMING, CV_8U, bytes_};
  }

  int descriptor_border() const override { return border_; }

 private:
  void drop_keypoints_near_border(const cv::Size& size, std::vector<cv::KeyPoint>& keypoints) const {
    const auto outside = [&](const cv::KeyPoint& keypoint) {
      const int x = cvRound(keypoint.pt.x);
      const int y = cvRound(keypoint.pt.y);
      return x < border_ || y < border_ || x >= size.width - border_ || y >= size.height - border_;
    };
    keypoints.erase(std::remove_if(keypoints.begin(), keypoints.end(), outside), keypoints.end());
  }

  // `sums` holds each pixel's box sum; a test compares those at its two pattern points.
  void describe(const cv::Mat& sums, const std::vector<cv::KeyPoint>& keypoints,
                cv::Mat& descriptors) const {
    const auto row_step = static_cast<std::ptrdiff_t>(sums.step1());
    std::vector<std::pair<std::ptrdiff_t, std::ptrdiff_t>> tests;
    tests.reserve(pattern_.size());
    for (const IntensityTest& test : pattern_)
      tests.emplace_back(test.x.y * row_step + test.x.x, test.y.y * row_step + test.y.x);

    for (size_t k = 0; k < keypoints.size(); ++k) {
      const std::int32_t* centre =
          sums.ptr<std::int32_t>(cvRound(keypoints[k].pt.y)) + cvRound(keypoints[k].pt.x);
      std::uint8_t* bits = descriptors.ptr<std::uint8_t>(static_cast<int>(k));
      for (size_t byte = 0; byte < tests.size() / 8; ++byte) {
        unsigned value = 0;
        for (unsigned bit = 0; bit < 8; ++bit) {
          const auto& test = tests[byte * 8 + bit];
          value |= unsigned(centre[test.first] < centre[test.second]) << bit;
        }
        bits[byte] = static_cast<std::uint8_t>(value);
      }
    }
  }

  int bytes_;
  int smoothing_half_;
  int border_;
  std::vector<IntensityTest> pattern_;
};

bearnav::Plugin* create_brief(const nlohmann::json& values) {
  const bearnav::Params params(values);
  const int bytes = params.integer_in("bytes", 16, 64);
  if (bytes != 16 && bytes != 32 && bytes != 64)
    throw bearnav::ParamError("/bytes", "expected 16, 32 or 64, got " + std::to_string(bytes));
  const int patch_size = params.integer_in("patch_size", 8, 128);
  const int smoothing_size = params.integer_in("smoothing_size", 1, 31);
  if (smoothing_size % 2 == 0)
    throw bearnav::ParamError("/smoothing_size", "expected an odd number (the box has a centre "
                                                 "pixel), got " + std::to_string(smoothing_size));
  return new BriefDescriptor(bytes, patch_size, smoothing_size);
}

// Patch 48 and a 9x9 kernel are the paper's choices (S = 48; Gaussian of sigma 2 over 9x9).
const bearnav::PluginDescriptor kBriefDescriptor{
    bearnav::kPluginAbiVersion,
    "brief",
    bearnav::PluginKind::Feature,
    "1.0.0",
    "BRIEF binary descriptor (Calonder et al. 2010): upright, box-smoothed 48 px patch, fixed "
    "Gaussian test pattern, Hamming norm; description only, pair it with a detector such as agast",
    R"({
      "bytes": 32,
      "patch_size": 48,
      "smoothing_size": 9
    })",
    &create_brief,
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(kBriefDescriptor)
