#pragma once
#include <opencv2/core.hpp>
#include <string>

#include "bearnav/robot.hpp"
#include "sensor_msgs.h"

namespace bearnav::ros2 {

// A sensor_msgs/Image (mono8, rgb8 or bgr8) as an 8-bit greyscale or BGR matrix that owns its
// pixels. Throws Error naming `topic` when the frame does not have the configured camera's size,
// has another encoding, or carries fewer bytes than its step and height promise.
cv::Mat decode_image(const sensor_msgs_msg_dds__Image_& image, const CameraInfo& camera,
                     const std::string& topic);

}  // namespace bearnav::ros2
