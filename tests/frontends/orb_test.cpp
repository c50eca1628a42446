#include <gtest/gtest.h>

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

}  // namespace
}  // namespace bearnav::test
