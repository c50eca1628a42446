#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "bearnav/image_io.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/synthetic.hpp"
#include "frontend_test_util.hpp"
#include "test_support.hpp"

namespace bearnav::test {
namespace {

struct Frontend {
  std::string detector;
  std::string descriptor;
};

std::string frontend_label(const testing::TestParamInfo<Frontend>& info) {
  return info.param.detector + "_" + info.param.descriptor;
}

class ShiftRecovery : public testing::TestWithParam<Frontend> {
 protected:
  FeaturePipeline pipeline() const {
    const Frontend& f = GetParam();
    // One object for both halves, as the config builder does, so ORB takes its combined path.
    auto detector = make_frontend(f.detector);
    auto descriptor = f.descriptor == f.detector ? detector : make_frontend(f.descriptor);
    return FeaturePipeline(detector, descriptor, f.detector, f.descriptor);
  }

  // The mode of the horizontal displacements of the ratio-tested matches must be the shift,
  // backed by a good share of the matches.
  void expect_mode_at_shift(const cv::Mat& map, const cv::Mat& view, int shift_px) const {
    const FeaturePipeline frontend = pipeline();
    const Features map_features = frontend.extract(map);
    const Features view_features = frontend.extract(view);
    const auto matches = match_features(map_features, view_features, MatchingParams{});
    ASSERT_GE(matches.size(), 50u);
    const DisplacementMode mode = horizontal_displacement_mode(matches);
    EXPECT_EQ(mode.shift_px, shift_px);
    EXPECT_GT(mode.count, 0.3 * matches.size()) << "of " << matches.size() << " matches";
  }
};

TEST_P(ShiftRecovery, SyntheticPairModeIsTheShift) {
  for (int shift : {37, -23}) {
    SCOPED_TRACE("shift " + std::to_string(shift));
    const SyntheticPair pair = synthetic_pair({1024, 384}, shift, 9);
    expect_mode_at_shift(pair.map, pair.view, shift);
  }
}

// A real photograph cropped twice: a scene point at column c is at c - shift in the map crop
// (which starts at column shift) and at c in the view crop (which starts at 0). The view is also
// brighter and noisy, like a later drive past the same place.
TEST_P(ShiftRecovery, ShiftedRealPhotographModeIsTheShift) {
  BEARNAV_REQUIRE_SHARED_DATA();
  const cv::Mat photo = read_gray_image(shared_datasets_dir() / "michigan/images/p01/m01.png");
  const int shift = 45;
  const int width = photo.cols - shift;
  const cv::Mat map = photo.colRange(shift, shift + width).clone();
  const cv::Mat view = with_gaussian_noise(photo.colRange(0, width) + 20, 5.0, 3);
  expect_mode_at_shift(map, view, shift);
}

INSTANTIATE_TEST_SUITE_P(Frontends, ShiftRecovery,
                         testing::Values(Frontend{"orb", "orb"}, Frontend{"agast", "brief"}),
                         frontend_label);

}  // namespace
}  // namespace bearnav::test
