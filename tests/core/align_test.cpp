#include <cstdio>

#include "bearnav/error.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/synthetic.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

Aligner aligner_for(const std::string& detector, const std::string& descriptor) {
  const Config config = Config::from_json(
      {{"feature", {{"detector", detector}, {"descriptor", descriptor}}}}, "test config");
  return make_aligner(config, test::build_registry());
}

// A real photograph cropped twice so that the view shows the scene `shift` px further right.
std::pair<cv::Mat, cv::Mat> shifted_crops(const cv::Mat& image, int shift) {
  const int margin = 60;
  const cv::Rect map_rect(margin, 0, image.cols - 2 * margin, image.rows);
  return {image(map_rect).clone(), image(map_rect - cv::Point(shift, 0)).clone()};
}

class AlignRealPhotograph : public ::testing::TestWithParam<std::pair<const char*, const char*>> {};

TEST_P(AlignRealPhotograph, RecoversAKnownShiftWithinTwoPixels) {
  BEARNAV_REQUIRE_SHARED_DATA();
  const cv::Mat photo = read_gray_image(test::shared_datasets_dir() / "michigan/images/p01/m01.png");
  const Aligner aligner = aligner_for(GetParam().first, GetParam().second);
  for (int shift : {23, -41, 0}) {
    const auto [map, view] = shifted_crops(photo, shift);
    const AlignResult result = aligner.align(map, view);
    ASSERT_TRUE(result.vote.conclusive) << "shift " << shift;
    EXPECT_NEAR(result.vote.shift_px, shift, 2.0) << aligner.pipeline().name();
    EXPECT_GT(result.vote.support, 50);
    std::printf("%s: true shift %+d px, found %+.2f px, support %d\n",
                aligner.pipeline().name().c_str(), shift, result.vote.shift_px, result.vote.support);
  }
}

INSTANTIATE_TEST_SUITE_P(Frontends, AlignRealPhotograph,
                         ::testing::Values(std::make_pair("orb", "orb"),
                                           std::make_pair("agast", "brief"),
                                           std::make_pair("surf", "surf"),
                                           std::make_pair("surf", "brief")),
                         [](const auto& info) {
                           return std::string(info.param.first) + "_" + info.param.second;
                         });

TEST(Align, BuiltInSyntheticPairIsRecovered) {
  const SyntheticPair pair = synthetic_pair({640, 240}, -29, 3);
  const AlignResult result = aligner_for("orb", "orb").align(pair.map, pair.view);
  ASSERT_TRUE(result.vote.conclusive);
  EXPECT_NEAR(result.vote.shift_px, -29, 2.0);
}

// The bench extracts every image with a fresh pipeline; align must give each image the same
// features, whatever image the pipeline saw before (here a rich map image that raises AGAST's
// adaptive threshold far above where a dim view needs it).
TEST(Align, EachImageIsExtractedAsByAFreshPipeline) {
  const Config config = Config::from_json(
      {{"feature", {{"detector", {{"name", "agast"}, {"params", {{"threshold", 5}, {"max_features", 300}}}}},
                    {"descriptor", "brief"}}}},
      "test config");
  const Aligner aligner = make_aligner(config, test::build_registry());
  const cv::Mat map = procedural_texture({640, 480}, 3);
  cv::Mat view;
  procedural_texture({640, 480}, 4).convertTo(view, CV_8U, 0.3, 60.0);
  for (int run = 0; run < 2; ++run) {
    const AlignResult result = aligner.align(map, view);
    const Features fresh = make_pipeline(config, test::build_registry())->extract(view);
    ASSERT_EQ(result.view_features.keypoints.size(), fresh.keypoints.size()) << "run " << run;
    EXPECT_EQ(cv::norm(result.view_features.descriptors, fresh.descriptors, cv::NORM_HAMMING), 0);
    const Features fresh_map = make_pipeline(config, test::build_registry())->extract(map);
    EXPECT_EQ(result.map_features.keypoints.size(), fresh_map.keypoints.size()) << "run " << run;
  }
}

TEST(Align, DifferentHeightsAreRefused) {
  const cv::Mat a = procedural_texture({320, 240}, 1), b = procedural_texture({320, 200}, 1);
  EXPECT_THROW(aligner_for("orb", "orb").align(a, b), Error);
}

TEST(Align, FeaturelessImagesAreInconclusive) {
  const cv::Mat blank(240, 320, CV_8U, cv::Scalar(128));
  for (const auto& [detector, descriptor] : {std::pair<const char*, const char*>{"orb", "orb"},
                                             {"agast", "brief"}}) {
    const AlignResult result = aligner_for(detector, descriptor).align(blank, blank);
    EXPECT_FALSE(result.vote.conclusive) << detector;
    EXPECT_TRUE(result.matches.empty());
  }
}

TEST(Align, DescriptorOnlyPluginCannotDetect) {
  try {
    aligner_for("brief", "brief");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("test config: /feature/detector/name: 'brief' only "
                                          "describes keypoints",
                                          0),
              0u)
        << e.what();
  }
}

}  // namespace
}  // namespace bearnav
