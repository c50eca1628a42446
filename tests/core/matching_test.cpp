#include "bearnav/error.hpp"
#include "bearnav/pipeline.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

// Binary features whose descriptors are copies of `rows` with `flips` bits changed.
Features binary_features(const cv::Mat& rows, int flips, float x_offset) {
  Features features;
  features.info = {cv::NORM_HAMMING, CV_8U, rows.cols};
  features.descriptors = rows.clone();
  for (int r = 0; r < rows.rows; ++r) {
    for (int f = 0; f < flips; ++f) features.descriptors.at<uchar>(r, f % rows.cols) ^= 1 << (f % 8);
    features.keypoints.emplace_back(cv::Point2f(10.f * r + x_offset, 5.f), 7.f);
  }
  return features;
}

cv::Mat random_rows(int n, int bytes, int seed) {
  cv::Mat rows(n, bytes, CV_8U);
  cv::RNG(seed).fill(rows, cv::RNG::UNIFORM, 0, 256);
  return rows;
}

TEST(Matching, NearestNeighboursPairTheSameFeatures) {
  const cv::Mat rows = random_rows(50, 32, 1);
  const auto matches =
      match_features(binary_features(rows, 0, 0), binary_features(rows, 5, 12.f), {0.8, false});
  ASSERT_EQ(matches.size(), 50u);
  for (const auto& m : matches) {
    EXPECT_FLOAT_EQ(m.view_point.x - m.map_point.x, 12.f);
    EXPECT_FLOAT_EQ(m.distance, 5.f);
  }
}

TEST(Matching, RatioTestDropsAmbiguousFeatures) {
  cv::Mat rows = random_rows(20, 32, 2);
  rows.row(1).copyTo(rows.row(0));  // two identical map features: ambiguous for their partner
  const Features map = binary_features(rows, 0, 0);
  const auto strict = match_features(map, binary_features(rows, 3, 0), {0.7, false});
  EXPECT_EQ(strict.size(), 18u);
  const auto without_ratio = match_features(map, binary_features(rows, 3, 0), {1.0, false});
  EXPECT_EQ(without_ratio.size(), 20u);
}

TEST(Matching, CrossCheckKeepsMutualNearestNeighboursOnly) {
  const cv::Mat map_rows = random_rows(10, 32, 3);
  cv::Mat view_rows;
  cv::vconcat(map_rows, map_rows.row(4), view_rows);  // two views of map feature 4
  Features view = binary_features(view_rows, 0, 0);
  view.descriptors.at<uchar>(10, 0) ^= 0xFF;  // the copy is further from it than the original
  const Features map = binary_features(map_rows, 0, 0);
  EXPECT_EQ(match_features(map, view, {1.0, false}).size(), 11u);
  EXPECT_EQ(match_features(map, view, {1.0, true}).size(), 10u);
}

TEST(Matching, MismatchedDescriptorsAreRefused) {
  Features binary = binary_features(random_rows(5, 32, 4), 0, 0);
  Features real;
  real.info = {cv::NORM_L2, CV_32F, 64};
  real.descriptors = cv::Mat::zeros(5, 64, CV_32F);
  real.keypoints = binary.keypoints;
  try {
    match_features(binary, real, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "cannot match Hamming descriptors of 32 elements against L2 descriptors of 64 "
                 "elements");
  }
}

TEST(Matching, EmptySetsGiveNoMatches) {
  const Features some = binary_features(random_rows(5, 32, 5), 0, 0);
  EXPECT_TRUE(match_features(Features{}, some, {}).empty());
  EXPECT_TRUE(match_features(some, Features{}, {}).empty());
}

}  // namespace
}  // namespace bearnav
