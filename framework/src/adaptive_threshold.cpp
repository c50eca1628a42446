#include "bearnav/adaptive_threshold.hpp"

#include <algorithm>

namespace bearnav {

AdaptiveThreshold::AdaptiveThreshold(double initial_threshold, int target, double min_threshold,
                                     double max_threshold, double overshoot)
    : threshold_(initial_threshold),
      target_(target),
      min_threshold_(min_threshold),
      max_threshold_(max_threshold),
      overshoot_(overshoot) {}

void keep_strongest(std::vector<cv::KeyPoint>& keypoints, int n) {
  auto stronger = [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    return a.response > b.response;
  };
  // stable so that equal responses keep detection order and results stay deterministic
  std::stable_sort(keypoints.begin(), keypoints.end(), stronger);
  if (n > 0 && static_cast<int>(keypoints.size()) > n) keypoints.resize(n);
}

void AdaptiveThreshold::update_and_trim(std::vector<cv::KeyPoint>& keypoints) {
  if (target_ <= 0) return;
  const auto found = static_cast<double>(keypoints.size());
  keep_strongest(keypoints, 0);
  if (found > target_ * (1.0 + overshoot_)) {
    threshold_ = keypoints[target_ - 1].response;
  } else if (found < target_) {
    // An empty frame (lens covered, darkness) halves rather than zeroes the threshold, so one
    // bad frame cannot flood the next ones with noise.
    const double ratio = found > 0 ? found / target_ : 0.5;
    threshold_ *= std::max(ratio, 0.5);
  }
  threshold_ = std::clamp(threshold_, min_threshold_, max_threshold_);
  if (static_cast<int>(keypoints.size()) > target_) keypoints.resize(target_);
}

}  // namespace bearnav
