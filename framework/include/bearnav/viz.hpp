#pragma once
#include <opencv2/core.hpp>

#include "bearnav/pipeline.hpp"

namespace bearnav {

// The map image above the view, matched pairs joined by lines (inliers of the vote green,
// outliers red), and the vote's score curve underneath with the winning bins highlighted.
BEARNAV_API cv::Mat draw_alignment(const cv::Mat& map_image, const cv::Mat& view_image,
                                   const AlignResult& result);

}  // namespace bearnav
