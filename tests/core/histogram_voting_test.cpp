#include <random>

#include "bearnav/error.hpp"
#include "bearnav/voting.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

std::shared_ptr<VotingStrategy> histogram(nlohmann::json params = nlohmann::json::object()) {
  return test::build_registry().create_as<VotingStrategy>("histogram", PluginKind::Voting, params);
}

std::vector<Match> displacements(const std::vector<cv::Point2f>& shifts) {
  std::vector<Match> matches;
  float x = 100.f;
  for (const auto& d : shifts) {
    matches.push_back({{x, 50.f}, {x + d.x, 50.f + d.y}, 10.f});
    x += 3.f;
  }
  return matches;
}

const cv::Size kImage(1024, 384);

TEST(HistogramVoting, AllEqualDisplacements) {
  const auto result = histogram()->vote(displacements(std::vector<cv::Point2f>(10, {37, 0})), kImage);
  ASSERT_TRUE(result.conclusive);
  EXPECT_DOUBLE_EQ(result.shift_px, 37.0);
  EXPECT_EQ(result.support, 10);
  EXPECT_DOUBLE_EQ(result.confidence, 1.0);
}

TEST(HistogramVoting, NegativeDisplacementsBinLikePositiveOnes) {
  // -3 and +3 px share the centre bin; with truncation toward zero -25 would land there too.
  for (float sign : {1.f, -1.f}) {
    std::vector<cv::Point2f> shifts(6, {sign * 25.f, 0});
    for (int i = 0; i < 5; ++i) shifts.push_back({sign * 3.f, 0});
    const auto result = histogram({{"inlier_window_bins", 0.5}})->vote(displacements(shifts), kImage);
    ASSERT_TRUE(result.conclusive);
    EXPECT_DOUBLE_EQ(result.shift_px, sign * 25.0) << "sign " << sign;
    EXPECT_EQ(result.support, 6);
  }
}

TEST(HistogramVoting, ResultIsTheMeanOfTheInliersAmongOutliers) {
  std::mt19937 random(7);
  std::uniform_real_distribution<float> anywhere(-500.f, 500.f);
  std::normal_distribution<float> jitter(0.f, 2.f);
  std::vector<cv::Point2f> shifts;
  double sum = 0;
  for (int i = 0; i < 40; ++i) {
    shifts.push_back({-142.f + jitter(random), jitter(random)});
    sum += shifts.back().x;
  }
  for (int i = 0; i < 60; ++i) shifts.push_back({anywhere(random), anywhere(random) / 20});
  const auto result = histogram()->vote(displacements(shifts), kImage);
  ASSERT_TRUE(result.conclusive);
  EXPECT_NEAR(result.shift_px, -142.0, 1.5);
  EXPECT_GE(result.support, 40);
  EXPECT_LT(result.support, 48);  // a few random outliers may fall within 1.5 bins
  for (size_t i = 0; i < 40; ++i) EXPECT_TRUE(result.inliers[i]);
  EXPECT_NEAR(result.shift_px, sum / 40, 3.0);
}

TEST(HistogramVoting, VerticalDisplacementLimitRejectsMatches) {
  std::vector<cv::Point2f> shifts(10, {80, 120});
  shifts.push_back({-40, 2});
  shifts.push_back({-40, -3});
  shifts.push_back({-41, 0});
  const auto result = histogram()->vote(displacements(shifts), kImage);
  ASSERT_TRUE(result.conclusive);
  EXPECT_NEAR(result.shift_px, -40.33, 0.01);
  EXPECT_EQ(result.support, 3);
  EXPECT_FALSE(result.inliers[0]);
}

TEST(HistogramVoting, EmptyAndTooFewAreInconclusive) {
  const auto empty = histogram()->vote({}, kImage);
  EXPECT_FALSE(empty.conclusive);
  EXPECT_EQ(empty.support, 0);
  const auto few = histogram({{"min_support", 5}})->vote(
      displacements(std::vector<cv::Point2f>(4, {10, 0})), kImage);
  EXPECT_FALSE(few.conclusive);
  EXPECT_EQ(few.support, 4);
}

TEST(HistogramVoting, DisplacementsBeyondTheRangeDoNotVote) {
  const auto result = histogram({{"max_shift_px", 100}})->vote(
      displacements(std::vector<cv::Point2f>(10, {300, 0})), kImage);
  EXPECT_FALSE(result.conclusive);
  for (double s : result.scores) EXPECT_EQ(s, 0.0);
}

TEST(HistogramVoting, ScoreCurveCoversTheImageWidth) {
  const auto result = histogram()->vote(displacements({{0, 0}}), {200, 100});
  EXPECT_DOUBLE_EQ(result.curve_step_px, 20.0);
  EXPECT_DOUBLE_EQ(result.curve_origin_px, -210.0);
  EXPECT_EQ(result.scores.size(), 21u);
  EXPECT_EQ(result.scores[10], 1.0);
}

TEST(HistogramVoting, FlatHistogramIsInconclusive) {
  // Three votes every 20 px from -300 to +300: the plain vote finds a winner (support 9 >= 3),
  // the gated one sees a runner-up as strong as the winner.
  std::vector<cv::Point2f> shifts;
  for (int x = -300; x <= 300; x += 20)
    for (int i = 0; i < 3; ++i) shifts.push_back({static_cast<float>(x), 0});
  const auto plain = histogram({{"min_fraction", 0.0}, {"max_runner_up_ratio", 1.0}})
                         ->vote(displacements(shifts), kImage);
  EXPECT_TRUE(plain.conclusive);
  EXPECT_EQ(plain.support, 9);
  EXPECT_EQ(plain.runner_up_support, 9);
  EXPECT_EQ(plain.considered, 93);
  const auto gated = histogram({{"max_runner_up_ratio", 0.7}})->vote(displacements(shifts), kImage);
  EXPECT_FALSE(gated.conclusive);
  const auto by_fraction = histogram({{"min_fraction", 0.2}})->vote(displacements(shifts), kImage);
  EXPECT_FALSE(by_fraction.conclusive);
}

TEST(HistogramVoting, DistinctPeakAmongOutliersIsConclusive) {
  std::mt19937 random(7);
  std::uniform_real_distribution<float> anywhere(-500.f, 500.f);
  std::normal_distribution<float> jitter(0.f, 2.f);
  std::vector<cv::Point2f> shifts;
  for (int i = 0; i < 40; ++i) shifts.push_back({-142.f + jitter(random), 0.f});
  for (int i = 0; i < 60; ++i) shifts.push_back({anywhere(random), 0.f});
  const auto result = histogram({{"min_fraction", 0.2}, {"max_runner_up_ratio", 0.5}})
                          ->vote(displacements(shifts), kImage);
  ASSERT_TRUE(result.conclusive);
  EXPECT_NEAR(result.shift_px, -142.0, 1.5);
  EXPECT_LT(result.runner_up_support, result.support / 2);
}

TEST(HistogramVoting, TwoNearlyEqualPeaksAreInconclusive) {
  // The wild errors: 33 votes against 30 for another shift.
  std::vector<cv::Point2f> shifts(33, {100, 0});
  shifts.insert(shifts.end(), 30, {-200, 0});
  const auto plain = histogram({{"max_runner_up_ratio", 1.0}})->vote(displacements(shifts), kImage);
  EXPECT_TRUE(plain.conclusive);
  EXPECT_DOUBLE_EQ(plain.shift_px, 100.0);
  EXPECT_EQ(plain.runner_up_support, 30);
  EXPECT_FALSE(histogram({{"max_runner_up_ratio", 0.7}})->vote(displacements(shifts), kImage)
                   .conclusive);
}

TEST(HistogramVoting, RunnerUpLeavesOutTheWinnersSpread) {
  // 20 px bins, inliers within 1.5 bins: the winner's votes lie in its bin and the next ones. A
  // peak 1 or 3 bins away shares or touches them; 4 bins away it is a peak of its own.
  std::vector<cv::Point2f> shifts(20, {40, 0});
  shifts.insert(shifts.end(), 8, {60, 0});
  shifts.insert(shifts.end(), 6, {100, 0});
  const auto near = histogram()->vote(displacements(shifts), kImage);
  EXPECT_EQ(near.support, 28);
  // The 100 px votes, in the window around 120 px; the 60 px ones are the winner's.
  EXPECT_EQ(near.runner_up_support, 6);
  shifts.insert(shifts.end(), 7, {120, 0});
  const auto far = histogram()->vote(displacements(shifts), kImage);
  EXPECT_EQ(far.runner_up_support, 13);  // the window around 120 px also holds the 100 px votes
}

TEST(HistogramVoting, BadParametersNameTheKey) {
  try {
    histogram({{"bin_width", 0}});
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.pointer(), "/bin_width");
  }
  EXPECT_THROW(histogram({{"min_support", 0}}), ParamError);
  EXPECT_THROW(histogram({{"max_vertical_px", -1}}), ParamError);
  EXPECT_THROW(histogram({{"min_fraction", 1.5}}), ParamError);
  EXPECT_THROW(histogram({{"max_runner_up_ratio", -0.1}}), ParamError);
}

}  // namespace
}  // namespace bearnav
