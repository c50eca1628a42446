#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/error.hpp"
#include "bearnav/plot.hpp"

namespace {

using bearnav::plot::Axes;
using bearnav::plot::Series;
using bearnav::plot::Style;

Axes labelled(const std::string& title, const std::string& x_label, const std::string& y_label) {
  Axes axes;
  axes.title = title;
  axes.x_label = x_label;
  axes.y_label = y_label;
  return axes;
}

Series series(const std::string& label, std::vector<double> x, std::vector<double> y,
              Style style = Style::Line, std::optional<cv::Scalar> color = std::nullopt) {
  Series s;
  s.label = label;
  s.x = std::move(x);
  s.y = std::move(y);
  s.style = style;
  s.color = color;
  return s;
}

int pixels_of_color(const cv::Mat& image, cv::Scalar bgr) {
  cv::Mat mask;
  cv::inRange(image, bgr, bgr, mask);
  return cv::countNonZero(mask);
}

// Number of columns in a band of rows that contain the colour.
int columns_with_color(const cv::Mat& image, cv::Scalar bgr) {
  cv::Mat mask;
  cv::inRange(image, bgr, bgr, mask);
  cv::Mat column_hits;
  cv::reduce(mask, column_hits, 0, cv::REDUCE_MAX);
  return cv::countNonZero(column_hits);
}

TEST(Plot, XyChartHasRequestedSizeAndSeriesColour) {
  const cv::Scalar red(0, 0, 255), green(0, 200, 0);
  Series rising = series("rising", {0, 1, 2, 3}, {0, 1, 4, 9}, Style::LinePoints, red);
  Series flat = series("flat", {0, 3}, {2, 2}, Style::Line, green);
  Axes axes = labelled("Test chart", "x", "y");
  cv::Mat image = bearnav::plot::xy_chart(axes, {rising, flat}, {640, 400});
  ASSERT_EQ(image.size(), cv::Size(640, 400));
  ASSERT_EQ(image.type(), CV_8UC3);
  EXPECT_GT(pixels_of_color(image, red), 200);
  EXPECT_GT(pixels_of_color(image, green), 200);
  // The line spans most of the plot width (the data range fills the axes).
  EXPECT_GT(columns_with_color(image, green), 400);
}

TEST(Plot, OutputIsDeterministic) {
  Series cdf = series("cdf", {1, 5, 20, 80}, {0.1, 0.5, 0.8, 1.0}, Style::Step);
  Axes axes = labelled("CDF", "abs error [px]", "fraction of pairs");
  axes.log_x = true;
  cv::Mat first = bearnav::plot::xy_chart(axes, {cdf});
  cv::Mat second = bearnav::plot::xy_chart(axes, {cdf});
  EXPECT_EQ(cv::norm(first, second, cv::NORM_INF), 0.0);
}

TEST(Plot, LogAxisRejectsNonPositiveX) {
  Axes axes = labelled("log", "features", "error rate");
  axes.log_x = true;
  Series bad = series("bad", {0, 100}, {1, 2});
  EXPECT_THROW(bearnav::plot::xy_chart(axes, {bad}), bearnav::Error);
  axes.x_min = -1.0;
  Series good = series("good", {10, 100}, {1, 2});
  EXPECT_THROW(bearnav::plot::xy_chart(axes, {good}), bearnav::Error);
}

TEST(Plot, MismatchedSeriesLengthsAreAnError) {
  EXPECT_THROW(bearnav::plot::xy_chart({}, {series("s", {1, 2}, {1})}), bearnav::Error);
  EXPECT_THROW(bearnav::plot::bar_chart({}, {"a", "b"}, {"s"}, {{1.0}}), bearnav::Error);
}

TEST(Plot, EqualAspectKeepsCirclesRound) {
  const cv::Scalar blue(255, 0, 0);
  Series circle = series("path", {}, {}, Style::Line, blue);
  for (int i = 0; i <= 64; ++i) {
    circle.x.push_back(std::cos(i * CV_PI / 32));
    circle.y.push_back(std::sin(i * CV_PI / 32));
  }
  Axes axes = labelled("trajectory", "x [m]", "y [m]");
  axes.equal_aspect = true;
  cv::Mat image = bearnav::plot::xy_chart(axes, {circle}, {900, 400});
  cv::Mat mask;
  cv::inRange(image, blue, blue, mask);
  cv::Rect box = cv::boundingRect(mask);
  EXPECT_NEAR(static_cast<double>(box.width) / box.height, 1.0, 0.05);
}

TEST(Plot, BarHeightsFollowValues) {
  cv::Mat image = bearnav::plot::bar_chart(labelled("bars", "dataset", "error rate [%]"), {"a", "b"},
                                           {"low", "high"}, {{10, 10}, {40, 40}}, {600, 400});
  ASSERT_EQ(image.size(), cv::Size(600, 400));
  // Palette colours 0 and 1; the taller bars cover about four times the area.
  int low = pixels_of_color(image, cv::Scalar(180, 119, 31));
  int high = pixels_of_color(image, cv::Scalar(14, 127, 255));
  ASSERT_GT(low, 0);
  EXPECT_NEAR(static_cast<double>(high) / low, 4.0, 0.5);
}

TEST(Plot, HistogramHighlightsRequestedBins) {
  std::vector<double> counts(20, 5.0);
  cv::Mat image = bearnav::plot::histogram_chart(labelled("votes", "shift [px]", "votes"), counts, -100,
                                                 10, {7, 8}, {600, 300});
  int highlighted = columns_with_color(image, cv::Scalar(40, 40, 220));
  int plain = columns_with_color(image, cv::Scalar(180, 119, 31));
  // 2 of 20 equal-width bins.
  EXPECT_NEAR(static_cast<double>(highlighted) / (highlighted + plain), 0.1, 0.02);
}

TEST(Plot, StackPadsNarrowerImages) {
  cv::Mat wide(100, 300, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat narrow(50, 200, CV_8UC1, cv::Scalar(0));
  cv::Mat stacked = bearnav::plot::stack_vertically({wide, narrow});
  ASSERT_EQ(stacked.size(), cv::Size(300, 150));
  EXPECT_EQ(stacked.at<cv::Vec3b>(120, 250), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(stacked.at<cv::Vec3b>(120, 50), cv::Vec3b(0, 0, 0));
}

}  // namespace
