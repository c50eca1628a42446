#include <gtest/gtest.h>

#include <algorithm>

#include "bearnav/synthetic.hpp"
#include "frontend_test_util.hpp"

namespace bearnav::test {
namespace {

constexpr int kTarget = 500;

// The same kind of scene at dusk: little contrast, so a fixed threshold finds few corners.
cv::Mat dim_scene(std::uint32_t seed) {
  cv::Mat image;
  procedural_texture({640, 480}, seed).convertTo(image, CV_8U, 0.3, 60.0);
  return image;
}

size_t corner_count(FeatureFrontend& detector, const cv::Mat& image) {
  std::vector<cv::KeyPoint> keypoints;
  detector.detect(image, keypoints);
  return keypoints.size();
}

TEST(Agast, DetectsOnly) {
  auto agast = make_frontend("agast");
  EXPECT_TRUE(agast->can_detect());
  EXPECT_FALSE(agast->can_describe());
}

TEST(Agast, ThresholdRisesToTheTargetOnARichScene) {
  const cv::Mat scene = procedural_texture({640, 480}, 3);
  auto unlimited = make_frontend("agast", {{"threshold", 5}, {"max_features", 0}});
  ASSERT_GT(corner_count(*unlimited, scene), 3u * kTarget);

  auto adaptive = make_frontend("agast", {{"threshold", 5}, {"max_features", kTarget}});
  std::vector<cv::KeyPoint> keypoints;
  adaptive->detect(scene, keypoints);
  ASSERT_EQ(keypoints.size(), size_t(kTarget));
  for (size_t i = 1; i < keypoints.size(); ++i)
    ASSERT_GE(keypoints[i - 1].response, keypoints[i].response) << "strongest first";
  // Later frames run at the raised threshold: still the target, not far fewer.
  for (std::uint32_t frame = 1; frame <= 3; ++frame)
    EXPECT_GE(corner_count(*adaptive, procedural_texture({640, 480}, 3 + frame)), 0.9 * kTarget)
        << "frame " << frame;
  // The raised threshold shows on a scene with little contrast: far fewer corners than at 5.
  const cv::Mat dim = dim_scene(30);
  EXPECT_LT(corner_count(*adaptive, dim), 0.2 * corner_count(*unlimited, dim));
}

TEST(Agast, ThresholdFallsUntilTheCountNearsTheTargetOnADimScene) {
  auto fixed = make_frontend("agast", {{"threshold", 40}, {"max_features", 0}});
  auto adaptive = make_frontend("agast", {{"threshold", 40}, {"max_features", kTarget}});
  const size_t first = corner_count(*adaptive, dim_scene(20));
  ASSERT_LT(first, 0.3 * kTarget) << "the dim scene must start well short of the target";
  for (std::uint32_t frame = 1; frame <= 6; ++frame) {
    const size_t count = corner_count(*adaptive, dim_scene(20 + frame));
    EXPECT_LT(corner_count(*fixed, dim_scene(20 + frame)), 0.3 * kTarget) << "frame " << frame;
    // halving at most per frame, it needs a couple of frames to come down from 40
    if (frame >= 3) {
      EXPECT_GE(count, 0.8 * kTarget) << "frame " << frame;
      EXPECT_LE(count, size_t(kTarget)) << "frame " << frame;
    }
  }
}

TEST(Agast, UnlimitedKeepsEveryCorner) {
  const cv::Mat scene = procedural_texture({640, 480}, 3);
  auto unlimited = make_frontend("agast", {{"max_features", 0}});
  const size_t first = corner_count(*unlimited, scene);
  EXPECT_GT(first, size_t(kTarget));
  EXPECT_EQ(corner_count(*unlimited, scene), first) << "no adaptation without a target";
}

TEST(Agast, BorderKeepsTheTargetDescribable) {
  const cv::Mat scene = procedural_texture({640, 480}, 3);
  auto agast = make_frontend("agast", {{"threshold", 5}, {"max_features", kTarget}});
  std::vector<cv::KeyPoint> keypoints;
  agast->detect(scene, keypoints);
  ASSERT_EQ(keypoints.size(), size_t(kTarget));
  const int border = 28;  // the default
  for (const auto& k : keypoints) {
    ASSERT_GE(k.pt.x, border);
    ASSERT_GE(k.pt.y, border);
    ASSERT_LT(k.pt.x, scene.cols - border);
    ASSERT_LT(k.pt.y, scene.rows - border);
  }
  // BRIEF, whose patch needs 27 px, describes every one of them.
  cv::Mat descriptors;
  make_frontend("brief")->compute(scene, keypoints, descriptors);
  EXPECT_EQ(keypoints.size(), size_t(kTarget));

  auto edge_to_edge = make_frontend("agast", {{"threshold", 5}, {"max_features", 0}, {"border", 0}});
  std::vector<cv::KeyPoint> all;
  edge_to_edge->detect(scene, all);
  const auto near_edge = std::count_if(all.begin(), all.end(), [&](const cv::KeyPoint& k) {
    return k.pt.x < border || k.pt.y < border;
  });
  EXPECT_GT(near_edge, 0) << "border 0 reports corners at the edge";
}

}  // namespace
}  // namespace bearnav::test
