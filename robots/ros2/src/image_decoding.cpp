#include "image_decoding.hpp"

#include "bearnav/ros_messages.hpp"

namespace bearnav::ros2 {

cv::Mat decode_image(const sensor_msgs_msg_dds__Image_& image, const CameraInfo& camera,
                     const std::string& topic) {
  return decode_ros_image(image.encoding ? image.encoding : "", static_cast<int>(image.width),
                          static_cast<int>(image.height), image.step, image.data._buffer,
                          image.data._length, camera, "ros2 robot: image on " + topic + ": ");
}

}  // namespace bearnav::ros2
