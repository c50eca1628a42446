#include <gtest/gtest.h>

#include <cmath>

#include "bearnav/pipeline.hpp"
#include "bearnav/synthetic.hpp"
#include "frontend_test_util.hpp"

namespace bearnav::test {
namespace {

TEST(Orb, DetectsAndDescribesWithHamming) {
  auto orb = make_frontend("orb");
  EXPECT_TRUE(orb->can_detect());
  EXPECT_TRUE(orb->can_describe());
  const DescriptorInfo info = orb->descriptor_info();
  EXPECT_EQ(info.norm, cv::NORM_HAMMING);
  EXPECT_EQ(info.type, CV_8U);
  EXPECT_EQ(info.length, 32);
}

TEST(Orb, CombinedPathKeepsTheFeatureBudgetAndDescribesEveryKeypoint) {
  const cv::Mat scene = procedural_texture({640, 480}, 5);
  for (int budget : {200, 500}) {
    auto orb = make_frontend("orb", {{"max_features", budget}});
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    orb->detect_and_compute(scene, keypoints, descriptors);
    EXPECT_GT(keypoints.size(), 0.9 * budget);
    EXPECT_LE(keypoints.size(), size_t(budget));
    EXPECT_EQ(descriptors.rows, static_cast<int>(keypoints.size()));
    EXPECT_EQ(descriptors.cols, 32);
  }
}

TEST(Orb, SeparateHalvesAgreeWithTheCombinedPath) {
  const cv::Mat scene = procedural_texture({640, 480}, 5);
  auto orb = make_frontend("orb");
  std::vector<cv::KeyPoint> combined;
  cv::Mat combined_descriptors;
  orb->detect_and_compute(scene, combined, combined_descriptors);
  std::vector<cv::KeyPoint> separate;
  orb->detect(scene, separate);
  ASSERT_EQ(separate.size(), combined.size());
  cv::Mat separate_descriptors;
  orb->compute(scene, separate, separate_descriptors);
  ASSERT_EQ(separate_descriptors.rows, combined_descriptors.rows);
  EXPECT_LT(mean_row_hamming(separate_descriptors, combined_descriptors), 1.0);
}

TEST(Orb, UprightKeepsTheKeypointsButDescribesThemUnrotated) {
  const cv::Mat scene = procedural_texture({640, 480}, 5);
  auto oriented = make_frontend("orb");
  auto upright = make_frontend("orb", {{"upright", true}});
  std::vector<cv::KeyPoint> oriented_keypoints;
  cv::Mat oriented_descriptors;
  oriented->detect_and_compute(scene, oriented_keypoints, oriented_descriptors);
  std::vector<cv::KeyPoint> upright_keypoints;
  cv::Mat upright_descriptors;
  upright->detect_and_compute(scene, upright_keypoints, upright_descriptors);

  ASSERT_EQ(upright_keypoints.size(), oriented_keypoints.size());
  ASSERT_EQ(upright_descriptors.rows, static_cast<int>(upright_keypoints.size()));
  int oriented_off_zero = 0;
  for (size_t i = 0; i < upright_keypoints.size(); ++i) {
    EXPECT_EQ(upright_keypoints[i].pt, oriented_keypoints[i].pt);
    EXPECT_EQ(upright_keypoints[i].angle, 0.0f);
    if (std::abs(oriented_keypoints[i].angle) > 10.0f) ++oriented_off_zero;
  }
  // Texture corners point every way, so most oriented descriptors were steered; unrelated binary
  // strings differ in about half of their 256 bits (115 measured here).
  ASSERT_GT(oriented_off_zero, 0.8 * oriented_keypoints.size());
  EXPECT_GT(mean_row_hamming(upright_descriptors, oriented_descriptors), 80.0);
}

TEST(Orb, UprightSeparateHalvesAgreeWithTheCombinedPath) {
  const cv::Mat scene = procedural_texture({640, 480}, 5);
  auto orb = make_frontend("orb", {{"upright", true}});
  std::vector<cv::KeyPoint> combined;
  cv::Mat combined_descriptors;
  orb->detect_and_compute(scene, combined, combined_descriptors);
  std::vector<cv::KeyPoint> separate;
  orb->detect(scene, separate);
  cv::Mat separate_descriptors;
  orb->compute(scene, separate, separate_descriptors);
  ASSERT_EQ(separate_descriptors.rows, combined_descriptors.rows);
  EXPECT_EQ(mean_row_hamming(separate_descriptors, combined_descriptors), 0.0);
}

// Without rotation invariance the matches of an unrotated, shifted view must still agree on the
// shift, and more of them than the oriented descriptors give, whose angle estimates the view's
// noise perturbs.
TEST(Orb, UprightRecoversTheShiftOfASyntheticPair) {
  const SyntheticPair pair = synthetic_pair({1024, 384}, 37, 9);
  auto count_at_shift = [&](bool upright) {
    auto orb = make_frontend("orb", {{"upright", upright}, {"max_features", 1600}});
    const FeaturePipeline pipeline(orb, orb, "orb", "orb");
    const auto matches = match_features(pipeline.extract(pair.map), pipeline.extract(pair.view),
                                        MatchingParams{1.0, false});
    const DisplacementMode mode = horizontal_displacement_mode(matches);
    EXPECT_EQ(mode.shift_px, pair.shift_px) << (upright ? "upright" : "oriented");
    return mode.count;
  };
  const int oriented = count_at_shift(false);
  const int upright = count_at_shift(true);
  EXPECT_GT(upright, 600);
  EXPECT_GT(upright, oriented) << "oriented " << oriented;
}

}  // namespace
}  // namespace bearnav::test
