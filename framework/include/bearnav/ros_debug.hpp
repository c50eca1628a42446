#pragma once
#include <opencv2/core.hpp>
#include <vector>

#include "bearnav/export.hpp"
#include "bearnav/observer.hpp"

namespace bearnav {

// The debug output that the ROS robot backends publish while repeating, as stroll_bearnav did, so
// that rqt, RViz or Foxglove show what the robot sees. In libbearnav_tools (it draws with
// draw_alignment); a backend turns the values into its transport's messages.

// The vote of one step as the data of a std_msgs/Float32MultiArray: shift_px, support (votes for
// the winning shift), conclusive (0 or 1), bearing_rad, correction (rad/s), distance (m),
// map_index.
BEARNAV_API std::vector<float> ros_debug_vote(const TelemetryRecord& record);

// The match picture of an aligned step: the local map's thumbnail scaled to the view above the
// current view, matched pairs joined (inliers of the vote green, outliers red), the vote's curve
// below (as `bearnav align --viz`), at least 320 pixels wide (a narrower view is padded on the
// right). Continuous, 8-bit, BGR; empty when the step did not align.
BEARNAV_API cv::Mat ros_debug_picture(const StepSnapshot& snapshot);

// Publishes a repeat's steps through a backend's transport, building each message only while
// someone subscribes to it. Teaching steps publish nothing.
class BEARNAV_API RosDebugObserver : public StepObserver {
 public:
  void on_step(const StepSnapshot& snapshot) final;

 protected:
  virtual bool vote_wanted() const = 0;
  virtual void publish_vote(const std::vector<float>& values) = 0;
  virtual bool picture_wanted() const = 0;
  // `picture`: as ros_debug_picture returns it, sensor_msgs/Image encoding "bgr8".
  virtual void publish_picture(const cv::Mat& picture) = 0;
};

}  // namespace bearnav
