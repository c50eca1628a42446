// bearnav's STAR against OpenCV contrib 4.6's StarDetector (default parameters) on three images.
// The reference keypoints went through OpenCV's BRIEF, which drops those within 28 px of the
// border, so ours are compared where BRIEF would keep them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>

#include "bearnav/features.hpp"
#include "bearnav/synthetic.hpp"
#include "reference_data.hpp"
#include "test_support.hpp"

namespace {

constexpr int kBriefBorder = 28;  // OpenCV's BRIEF: patch 48 / 2 + kernel 9 / 2

bool kept_by_brief(const cv::KeyPoint& keypoint, const cv::Size& size) {
  return keypoint.pt.x >= kBriefBorder && keypoint.pt.y >= kBriefBorder &&
         keypoint.pt.x < size.width - kBriefBorder && keypoint.pt.y < size.height - kBriefBorder;
}

using Key = std::tuple<float, float, float>;  // x, y, size: STAR's keypoints are on whole pixels

TEST(StarConformance, MatchesOpenCvOnTheReferenceImages) {
  BEARNAV_REQUIRE_OPENCV_REFERENCE(dir);
  auto star = bearnav::test::build_registry().create_as<bearnav::FeatureFrontend>(
      "star", bearnav::PluginKind::Feature, nlohmann::json::object());
  ASSERT_TRUE(star->can_detect());
  ASSERT_FALSE(star->can_describe());
  for (const auto& image : bearnav::test::reference_images(dir)) {
    SCOPED_TRACE(image.name);
    const auto reference = bearnav::test::read_reference(dir, image.name, "star-brief");
    std::vector<cv::KeyPoint> ours;
    star->detect(image.image, ours);

    std::map<Key, float> reference_response;
    for (const auto& keypoint : reference.keypoints)
      reference_response[{keypoint.pt.x, keypoint.pt.y, keypoint.size}] = keypoint.response;
    std::map<Key, float> our_response;
    for (const auto& keypoint : ours)
      our_response[{keypoint.pt.x, keypoint.pt.y, keypoint.size}] = keypoint.response;

    int found = 0, response_differs = 0;
    for (const auto& [key, response] : reference_response) {
      const auto it = our_response.find(key);
      if (it == our_response.end()) continue;
      ++found;
      response_differs += std::abs(it->second - response) > 1e-4f * std::max(1.0f, std::abs(response));
    }
    int inside = 0, in_reference = 0;
    for (const auto& keypoint : ours) {
      if (!kept_by_brief(keypoint, image.image.size())) continue;
      ++inside;
      in_reference += reference_response.count({keypoint.pt.x, keypoint.pt.y, keypoint.size}) > 0;
    }
    const double n = static_cast<double>(reference.keypoints.size());
    std::printf("[star conformance] %-22s reference %4zu ours %4zu  found %5.1f%% (responses "
                "differ: %d)  ours inside BRIEF's border %4d, in the reference %5.1f%%\n",
                image.name.c_str(), reference.keypoints.size(), ours.size(), 100.0 * found / n,
                response_differs, inside, 100.0 * in_reference / std::max(inside, 1));
    EXPECT_GE(found, 0.95 * n);
    EXPECT_GE(in_reference, 0.9 * inside);
    EXPECT_EQ(response_differs, 0);
  }
}

// The border the pipeline passes from the descriptor is honoured.
TEST(StarDetector, KeepsOutOfTheDetectionBorder) {
  const cv::Mat image = bearnav::procedural_texture(cv::Size(640, 480), 5);
  auto star = bearnav::test::build_registry().create_as<bearnav::FeatureFrontend>(
      "star", bearnav::PluginKind::Feature, nlohmann::json::object());
  star->set_detection_border(100);
  std::vector<cv::KeyPoint> keypoints;
  star->detect(image, keypoints);
  ASSERT_FALSE(keypoints.empty());
  for (const auto& keypoint : keypoints) {
    EXPECT_GE(std::min(keypoint.pt.x, keypoint.pt.y), 100);
    EXPECT_LT(keypoint.pt.x, image.cols - 100);
    EXPECT_LT(keypoint.pt.y, image.rows - 100);
  }
}

}  // namespace
