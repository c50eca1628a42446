#include "bearnav/ros_debug.hpp"

#include <opencv2/imgproc.hpp>

#include "bearnav/map.hpp"
#include "bearnav/viz.hpp"

namespace bearnav {

std::vector<float> ros_debug_vote(const TelemetryRecord& r) {
  return {float(r.shift_px),    float(r.votes),      r.conclusive ? 1.f : 0.f,
          float(r.bearing_rad), float(r.correction), float(r.distance),
          float(r.map_index)};
}

cv::Mat ros_debug_picture(const StepSnapshot& snapshot) {
  if (!snapshot.aligned || snapshot.image.empty()) return {};
  // The map keeps a thumbnail: scaled to the view so that the matches' coordinates fit both.
  cv::Mat map_image(snapshot.image.size(), CV_8UC1, cv::Scalar(0));
  if (snapshot.local_map && !snapshot.local_map->thumbnail.empty())
    cv::resize(snapshot.local_map->thumbnail, map_image, snapshot.image.size());
  cv::Mat view_image = snapshot.image;
  // The vote's chart needs room for its legend: a narrow camera's images are padded on the
  // right, which keeps the matches' coordinates.
  constexpr int kMinWidth = 320;
  if (view_image.cols < kMinWidth) {
    const int pad = kMinWidth - view_image.cols;
    cv::copyMakeBorder(map_image, map_image, 0, 0, 0, pad, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    cv::copyMakeBorder(view_image, view_image, 0, 0, 0, pad, cv::BORDER_CONSTANT,
                       cv::Scalar::all(0));
  }
  cv::Mat picture = draw_alignment(map_image, view_image, *snapshot.aligned);
  if (picture.channels() == 1) cv::cvtColor(picture, picture, cv::COLOR_GRAY2BGR);
  return picture.isContinuous() ? picture : picture.clone();
}

void RosDebugObserver::on_step(const StepSnapshot& snapshot) {
  if (snapshot.teaching || !snapshot.record) return;
  if (vote_wanted()) publish_vote(ros_debug_vote(*snapshot.record));
  if (!picture_wanted()) return;
  const cv::Mat picture = ros_debug_picture(snapshot);
  if (!picture.empty()) publish_picture(picture);
}

}  // namespace bearnav
