#pragma once
#include <opencv2/core.hpp>
#include <vector>

#include "bearnav/export.hpp"

namespace bearnav {

// Keeps a detector near a target number of keypoints over successive frames, as the original
// system did: with far more than the target (beyond the allowed overshoot) the threshold rises to
// the response at the target rank; with too few it falls in proportion to the shortfall.
class BEARNAV_API AdaptiveThreshold {
 public:
  // target <= 0 disables adaptation and trimming.
  AdaptiveThreshold(double initial_threshold, int target, double min_threshold,
                    double max_threshold, double overshoot = 0.3);

  double threshold() const { return threshold_; }
  int target() const { return target_; }

  // Keeps the `target` strongest keypoints and sets the threshold for the next frame.
  void update_and_trim(std::vector<cv::KeyPoint>& keypoints);

 private:
  double threshold_;
  int target_;
  double min_threshold_;
  double max_threshold_;
  double overshoot_;
};

// Keeps the n strongest keypoints by response (all when n <= 0), in order of decreasing response.
BEARNAV_API void keep_strongest(std::vector<cv::KeyPoint>& keypoints, int n);

}  // namespace bearnav
