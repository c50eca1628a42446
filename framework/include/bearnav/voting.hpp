#pragma once
#include <cstdint>
#include <cstring>
#include <limits>
#include <opencv2/core.hpp>
#include <vector>

#include "bearnav/plugin.hpp"

namespace bearnav {

// One matched pair: a feature of the taught (map) image and its partner in the current view.
struct Match {
  cv::Point2f map_point;
  cv::Point2f view_point;
  float distance = 0.f;  // descriptor distance in the descriptor's norm
};

// Matches carry positions, not indices: a feature is found again by the exact bits of its
// position, which the matcher copies from the keypoint unchanged.
inline std::uint64_t position_key(const cv::Point2f& point) {
  std::uint32_t x = 0, y = 0;
  std::memcpy(&x, &point.x, 4);
  std::memcpy(&y, &point.y, 4);
  return (std::uint64_t(x) << 32) | y;
}

struct VoteResult {
  // False when too few matches agree: the caller must then steer by the path profile alone and
  // must not read shift_px.
  bool conclusive = false;
  double shift_px = 0.0;  // view x minus map x of the scene (positive: scene moved right)
  int support = 0;        // matches that agree with shift_px
  double confidence = 0.0;  // 0..1, support relative to all considered matches
  int considered = 0;       // matches that voted (within the strategy's limits)
  // Support of the strongest other peak, counted as the winner's but over votes that the winner's
  // inliers do not share; 0 when the strategy does not look for one. A flat curve shows as a
  // runner-up nearly as strong as the winner.
  int runner_up_support = 0;
  std::vector<bool> inliers;  // one per input match

  // The score curve the strategy used, for display: scores[i] belongs to shift
  // curve_origin_px + i * curve_step_px.
  std::vector<double> scores;
  double curve_origin_px = 0.0;
  double curve_step_px = 1.0;
};

// Turns matched pairs into a horizontal shift, in the manner of a Nav2 plugin: a narrow interface,
// configured once from its parameters, then called once per frame.
class BEARNAV_API VotingStrategy : public Plugin {
 public:
  ~VotingStrategy() override;
  virtual VoteResult vote(const std::vector<Match>& matches, const cv::Size& image_size) = 0;

  // Matches whose |view y - map y| exceeds this never count in vote(). With matching's
  // prune_vertical the Aligner gives it to the matcher, which then considers only candidates
  // within it: the limit lives here alone.
  virtual double max_vertical_displacement() const {
    return std::numeric_limits<double>::infinity();
  }
};

}  // namespace bearnav
