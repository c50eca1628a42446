#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "bearnav/brief_pattern.hpp"
#include "bearnav/error.hpp"
#include "bearnav/synthetic.hpp"
#include "frontend_test_util.hpp"

namespace bearnav::test {
namespace {

constexpr int kBriefBits = 256;

cv::Mat scene() { return procedural_texture({640, 480}, 7); }

std::vector<cv::KeyPoint> corners_of(const cv::Mat& image) {
  std::vector<cv::KeyPoint> keypoints;
  make_frontend("agast")->detect(image, keypoints);
  return keypoints;
}

// Describes `image` at `keypoints`, which must all survive the border check, so that rows of
// different calls correspond.
cv::Mat describe_all(FeatureFrontend& brief, const cv::Mat& image,
                     std::vector<cv::KeyPoint> keypoints) {
  const size_t asked = keypoints.size();
  cv::Mat descriptors;
  brief.compute(image, keypoints, descriptors);
  EXPECT_EQ(keypoints.size(), asked);
  return descriptors;
}

// Keypoints away from the border, so none is dropped.
std::vector<cv::KeyPoint> inner_corners(const cv::Mat& image) {
  std::vector<cv::KeyPoint> keypoints;
  for (const cv::KeyPoint& k : corners_of(image)) {
    if (k.pt.x >= 40 && k.pt.y >= 40 && k.pt.x < image.cols - 40 && k.pt.y < image.rows - 40)
      keypoints.push_back(k);
  }
  return keypoints;
}

TEST(Brief, DeclaresAHammingDescriptorOnly) {
  auto brief = make_frontend("brief");
  EXPECT_FALSE(brief->can_detect());
  EXPECT_TRUE(brief->can_describe());
  const DescriptorInfo info = brief->descriptor_info();
  EXPECT_EQ(info.norm, cv::NORM_HAMMING);
  EXPECT_EQ(info.type, CV_8U);
  EXPECT_EQ(info.length, 32);
  std::vector<cv::KeyPoint> keypoints;
  EXPECT_THROW(brief->detect(scene(), keypoints), Error);
}

// The descriptor by its definition, pixel by pixel: bit i is set iff the sum of the grey levels
// in the box around the keypoint plus test i's first point is below that around its second.
// The plugin computes the same sums another way, for speed; its bits must not change.
TEST(Brief, BitsAreTheBoxSumTestsOfThePattern) {
  const cv::Mat image = scene();
  const std::vector<cv::KeyPoint> keypoints = inner_corners(image);
  ASSERT_GT(keypoints.size(), 100u);
  for (const int smoothing : {1, 9, 31}) {
    for (const int bytes : {16, 32, 64}) {
      auto brief = make_frontend("brief", {{"bytes", bytes}, {"smoothing_size", smoothing}});
      const cv::Mat descriptors = describe_all(*brief, image, keypoints);
      const auto pattern = brief::gaussian_test_pattern(bytes * 8, 48);
      const int half = smoothing / 2;
      const auto box = [&](cv::Point at) {
        int sum = 0;
        for (int y = at.y - half; y <= at.y + half; ++y)
          for (int x = at.x - half; x <= at.x + half; ++x) sum += image.at<std::uint8_t>(y, x);
        return sum;
      };
      int wrong = 0;
      for (std::size_t k = 0; k < keypoints.size(); k += 7) {
        const cv::Point centre(cvRound(keypoints[k].pt.x), cvRound(keypoints[k].pt.y));
        for (std::size_t i = 0; i < pattern.size(); ++i) {
          const bool bit = (descriptors.at<std::uint8_t>(int(k), int(i / 8)) >> (i % 8)) & 1;
          wrong += bit != (box(centre + pattern[i].x) < box(centre + pattern[i].y));
        }
      }
      EXPECT_EQ(wrong, 0) << "bytes " << bytes << ", smoothing " << smoothing;
    }
  }
}

TEST(Brief, SameImageGivesIdenticalBitsTwiceAndAcrossInstances) {
  const cv::Mat image = scene();
  const auto keypoints = inner_corners(image);
  ASSERT_GT(keypoints.size(), 200u);
  auto first = make_frontend("brief");
  auto second = make_frontend("brief");
  const cv::Mat once = describe_all(*first, image, keypoints);
  const cv::Mat again = describe_all(*first, image, keypoints);
  const cv::Mat other = describe_all(*second, image, keypoints);
  ASSERT_EQ(once.rows, static_cast<int>(keypoints.size()));
  ASSERT_EQ(once.cols, 32);
  ASSERT_EQ(once.type(), CV_8U);
  EXPECT_EQ(cv::norm(once, again, cv::NORM_HAMMING), 0.0);
  EXPECT_EQ(cv::norm(once, other, cv::NORM_HAMMING), 0.0);
}

// Pairs of different corners: independent bits, so about half of them differ.
double mean_distance_between_different_corners(const cv::Mat& descriptors) {
  double total = 0.0;
  int pairs = 0;
  for (int r = 0; r + 1 < descriptors.rows; r += 2, ++pairs)
    total += hamming(descriptors, r, descriptors, r + 1);
  return total / pairs;
}

TEST(Brief, DistinctKeypointsGiveUnrelatedDescriptors) {
  const cv::Mat image = scene();
  const cv::Mat descriptors = describe_all(*make_frontend("brief"), image, inner_corners(image));
  const double mean = mean_distance_between_different_corners(descriptors);
  EXPECT_GT(mean, 0.4 * kBriefBits);
  EXPECT_LT(mean, 0.6 * kBriefBits);
}

TEST(Brief, BrightnessOffsetLeavesBitsUnchangedWithoutSaturation) {
  cv::Mat image;
  scene().convertTo(image, CV_8U, 215.0 / 255.0);  // room for +40 without clipping
  const cv::Mat brighter = image + 40;
  const auto keypoints = inner_corners(image);
  auto brief = make_frontend("brief");
  const cv::Mat original = describe_all(*brief, image, keypoints);
  const cv::Mat shifted = describe_all(*brief, brighter, keypoints);
  EXPECT_EQ(cv::norm(original, shifted, cv::NORM_HAMMING), 0.0);
}

TEST(Brief, BrightnessOffsetWithSaturationChangesFewBits) {
  const cv::Mat image = scene();
  const cv::Mat brighter = image + 40;
  const double saturated = cv::countNonZero(brighter == 255) / static_cast<double>(image.total());
  ASSERT_GT(saturated, 0.01) << "the scene must clip somewhere for this test to mean anything";
  const auto keypoints = inner_corners(image);
  auto brief = make_frontend("brief");
  const double mean = mean_row_hamming(describe_all(*brief, image, keypoints),
                                       describe_all(*brief, brighter, keypoints));
  EXPECT_LT(mean, 0.05 * kBriefBits);
}

TEST(Brief, GaussianNoiseChangesFewBitsComparedWithUnrelatedPatches) {
  const cv::Mat image = scene();
  const auto keypoints = inner_corners(image);
  auto brief = make_frontend("brief");
  const cv::Mat clean = describe_all(*brief, image, keypoints);
  const double unrelated = mean_distance_between_different_corners(clean);
  for (double sigma : {5.0, 10.0}) {
    const cv::Mat noisy = describe_all(*brief, with_gaussian_noise(image, sigma, 11), keypoints);
    const double mean = mean_row_hamming(clean, noisy);
    EXPECT_LT(mean, 0.05 * kBriefBits) << "noise sigma " << sigma;
    EXPECT_LT(mean, 0.1 * unrelated) << "noise sigma " << sigma;
  }
}

// The reason the paper smooths first: single pixels flip their comparisons under noise.
TEST(Brief, SmoothingIsWhatMakesTheBitsRobustToNoise) {
  const cv::Mat image = scene();
  const cv::Mat noisy_image = with_gaussian_noise(image, 8.0, 11);
  const auto keypoints = inner_corners(image);
  const auto flipped_bits = [&](int smoothing_size) {
    auto brief = make_frontend("brief", {{"smoothing_size", smoothing_size}});
    return mean_row_hamming(describe_all(*brief, image, keypoints),
                            describe_all(*brief, noisy_image, keypoints));
  };
  EXPECT_LT(flipped_bits(9), 0.5 * flipped_bits(1));
}

TEST(Brief, DropsKeypointsWhosePatchLeavesTheImage) {
  const cv::Mat image = scene();
  // Default patch 48 (pattern radius 23) and 9x9 smoothing: the patch fits from 27 px in.
  const int last_x = image.cols - 28;
  const int last_y = image.rows - 28;
  std::vector<cv::KeyPoint> keypoints = {
      {{27.f, 27.f}, 7.f},        {{26.f, 200.f}, 7.f},           {{200.f, 26.f}, 7.f},
      {{float(last_x), 200.f}, 7.f}, {{float(last_x + 1), 200.f}, 7.f},
      {{200.f, float(last_y)}, 7.f}, {{200.f, float(last_y + 1)}, 7.f}, {{-5.f, -5.f}, 7.f}};
  cv::Mat descriptors;
  make_frontend("brief")->compute(image, keypoints, descriptors);
  ASSERT_EQ(keypoints.size(), 3u);
  EXPECT_EQ(keypoints[0].pt, cv::Point2f(27.f, 27.f));
  EXPECT_EQ(keypoints[1].pt, cv::Point2f(float(last_x), 200.f));
  EXPECT_EQ(keypoints[2].pt, cv::Point2f(200.f, float(last_y)));
  EXPECT_EQ(descriptors.rows, 3);
}

TEST(Brief, NoKeypointsGiveAnEmptyDescriptorMatrix) {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  make_frontend("brief")->compute(scene(), keypoints, descriptors);
  EXPECT_EQ(descriptors.rows, 0);
}

TEST(Brief, ShorterDescriptorsArePrefixesOfLongerOnes) {
  const cv::Mat image = scene();
  const auto keypoints = inner_corners(image);
  const cv::Mat longest = describe_all(*make_frontend("brief", {{"bytes", 64}}), image, keypoints);
  ASSERT_EQ(longest.cols, 64);
  for (int bytes : {16, 32}) {
    auto brief = make_frontend("brief", {{"bytes", bytes}});
    EXPECT_EQ(brief->descriptor_info().length, bytes);
    const cv::Mat shorter = describe_all(*brief, image, keypoints);
    ASSERT_EQ(shorter.cols, bytes);
    EXPECT_EQ(cv::norm(shorter, longest.colRange(0, bytes), cv::NORM_HAMMING), 0.0);
  }
}

}  // namespace
}  // namespace bearnav::test
