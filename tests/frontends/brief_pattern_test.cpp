#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "bearnav/brief_pattern.hpp"

namespace bearnav::brief {
namespace {

TEST(BriefPattern, StaysInsideThePatchAndNeverComparesAPointWithItself) {
  const auto pattern = gaussian_test_pattern(512, 48);
  ASSERT_EQ(pattern.size(), 512u);
  const int radius = pattern_radius(48);
  EXPECT_EQ(radius, 23);
  for (const IntensityTest& test : pattern) {
    EXPECT_NE(test.x, test.y);
    for (const cv::Point& p : {test.x, test.y}) {
      EXPECT_LE(std::abs(p.x), radius);
      EXPECT_LE(std::abs(p.y), radius);
    }
  }
}

TEST(BriefPattern, CoordinatesFollowAGaussianOfSigmaOneFifthOfThePatch) {
  const auto pattern = gaussian_test_pattern(512, 48);
  double sum = 0.0;
  double squares = 0.0;
  int n = 0;
  for (const IntensityTest& test : pattern) {
    for (int c : {test.x.x, test.x.y, test.y.x, test.y.y}) {
      sum += c;
      squares += double(c) * c;
      ++n;
    }
  }
  const double mean = sum / n;
  const double sigma = std::sqrt(squares / n - mean * mean);
  // sigma = 48 / 5 = 9.6 before the redraws at +-23 px (2.4 sigma), which trim it by about 5 %.
  EXPECT_NEAR(mean, 0.0, 0.6);
  EXPECT_GT(sigma, 0.88 * 9.6);
  EXPECT_LT(sigma, 1.0 * 9.6);
}

TEST(BriefPattern, IsFixedBySeedAndDiffersBetweenSeeds) {
  const auto a = gaussian_test_pattern(256, 48);
  const auto b = gaussian_test_pattern(256, 48);
  const auto other = gaussian_test_pattern(256, 48, kPatternSeed + 1);
  int same_as_other = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x);
    EXPECT_EQ(a[i].y, b[i].y);
    same_as_other += a[i].x == other[i].x && a[i].y == other[i].y;
  }
  EXPECT_LT(same_as_other, 5);
}

// Maps taught on one machine are repeated on another, so every build must draw this very pattern;
// these entries were recorded once and must never change.
TEST(BriefPattern, IsTheSameOnEveryMachine) {
  const auto pattern = gaussian_test_pattern(512, 48);
  const auto expect_test = [&](size_t i, cv::Point x, cv::Point y) {
    EXPECT_EQ(pattern[i].x, x) << "test " << i;
    EXPECT_EQ(pattern[i].y, y) << "test " << i;
  };
  expect_test(0, {2, -5}, {-1, -5});
  expect_test(1, {-4, 1}, {-20, 15});
  expect_test(255, {1, 0}, {1, -3});
  expect_test(511, {-6, 14}, {-9, 12});
}

}  // namespace
}  // namespace bearnav::brief
