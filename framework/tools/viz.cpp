#include "bearnav/viz.hpp"

#include <opencv2/imgproc.hpp>

#include "bearnav/image_io.hpp"
#include "bearnav/plot.hpp"

namespace bearnav {

cv::Mat draw_alignment(const cv::Mat& map_image, const cv::Mat& view_image,
                       const AlignResult& result) {
  cv::Mat map_bgr, view_bgr;
  cv::cvtColor(to_gray(map_image), map_bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(to_gray(view_image), view_bgr, cv::COLOR_GRAY2BGR);
  const int width = std::max(map_bgr.cols, view_bgr.cols);
  cv::Mat pair(map_bgr.rows + view_bgr.rows, width, CV_8UC3, cv::Scalar::all(0));
  map_bgr.copyTo(pair(cv::Rect(0, 0, map_bgr.cols, map_bgr.rows)));
  view_bgr.copyTo(pair(cv::Rect(0, map_bgr.rows, view_bgr.cols, view_bgr.rows)));

  const cv::Scalar inlier_colour(60, 220, 60), outlier_colour(50, 50, 230);
  const cv::Point2f view_offset(0.f, static_cast<float>(map_bgr.rows));
  // outliers first, so the agreeing pairs stay visible on top
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t i = 0; i < result.matches.size(); ++i) {
      const bool inlier = i < result.vote.inliers.size() && result.vote.inliers[i];
      if (inlier != (pass == 1)) continue;
      const auto& m = result.matches[i];
      const cv::Scalar colour = inlier ? inlier_colour : outlier_colour;
      cv::line(pair, m.map_point, m.view_point + view_offset, colour, 1, cv::LINE_AA);
      cv::circle(pair, m.map_point, 3, colour, 1, cv::LINE_AA);
      cv::circle(pair, m.view_point + view_offset, 3, colour, 1, cv::LINE_AA);
    }
  }

  std::vector<int> highlight;
  if (result.vote.conclusive && result.vote.curve_step_px > 0) {
    const int winner = static_cast<int>(
        std::floor((result.vote.shift_px - result.vote.curve_origin_px) / result.vote.curve_step_px));
    highlight.push_back(winner);
  }
  plot::Axes axes;
  axes.title = result.vote.conclusive
                   ? cv::format("votes per horizontal shift: %+.1f px, support %d of %zu matches",
                                result.vote.shift_px, result.vote.support, result.matches.size())
                   : cv::format("votes per horizontal shift: inconclusive (%zu matches)",
                                result.matches.size());
  axes.x_label = "shift (view x - map x), px";
  axes.y_label = "votes";
  const cv::Mat histogram =
      plot::histogram_chart(axes, result.vote.scores, result.vote.curve_origin_px,
                            result.vote.curve_step_px, highlight, cv::Size(width, 260));
  return plot::stack_vertically({pair, histogram});
}

}  // namespace bearnav
