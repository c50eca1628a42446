#pragma once
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/export.hpp"

namespace bearnav::plot {

// Minimal charts drawn with OpenCV, so reports need no plotting toolchain. Every chart has a
// title, labelled axes with ticks, and a legend when there is more than one series.

enum class Style { Line, Points, LinePoints, Step };

struct Series {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
  Style style = Style::Line;
  std::optional<cv::Scalar> color{};  // BGR; a distinct palette colour when unset
};

struct Axes {
  std::string title;
  std::string x_label;
  std::string y_label;
  bool log_x = false;
  bool equal_aspect = false;  // for trajectories in metres
  std::optional<double> x_min{}, x_max{}, y_min{}, y_max{};
};

// Lines, points or steps (a CDF) on shared axes.
BEARNAV_API cv::Mat xy_chart(const Axes& axes, const std::vector<Series>& series,
                             cv::Size size = {900, 560});

// Grouped bars: values[s][g] is series s in group g (e.g. pipeline s on dataset g).
BEARNAV_API cv::Mat bar_chart(const Axes& axes, const std::vector<std::string>& groups,
                              const std::vector<std::string>& series_labels,
                              const std::vector<std::vector<double>>& values,
                              cv::Size size = {900, 560});

// Histogram bars (e.g. the vote histogram under an alignment picture): bar i covers
// [origin + i*step, origin + (i+1)*step); `highlight` bins are drawn in another colour.
BEARNAV_API cv::Mat histogram_chart(const Axes& axes, const std::vector<double>& counts,
                                    double origin, double step,
                                    const std::vector<int>& highlight, cv::Size size);

// Stacks charts or images of equal width vertically (pads narrower ones).
BEARNAV_API cv::Mat stack_vertically(const std::vector<cv::Mat>& images);

}  // namespace bearnav::plot
