#include "image_decoding.hpp"

#include <opencv2/imgproc.hpp>

#include "bearnav/error.hpp"

namespace bearnav::ros2 {

cv::Mat decode_image(const sensor_msgs_msg_dds__Image_& image, const CameraInfo& camera,
                     const std::string& topic) {
  const std::string encoding = image.encoding ? image.encoding : "";
  const std::string what = "ros2 robot: image on " + topic + ": ";
  int channels = 0;
  if (encoding == "mono8") channels = 1;
  else if (encoding == "rgb8" || encoding == "bgr8") channels = 3;
  else
    throw Error(what + "encoding \"" + encoding +
                "\" is not supported; expected mono8, rgb8 or bgr8 (set the camera driver's "
                "output encoding)");
  const int width = static_cast<int>(image.width);
  const int height = static_cast<int>(image.height);
  if (width != camera.width || height != camera.height)
    throw Error(what + "frames are " + std::to_string(width) + "x" + std::to_string(height) +
                ", but robot params /camera say " + std::to_string(camera.width) + "x" +
                std::to_string(camera.height) + "; set camera.width and camera.height to the "
                "camera's resolution");
  const std::size_t row_bytes = static_cast<std::size_t>(width) * channels;
  const std::size_t needed = static_cast<std::size_t>(image.step) * (height - 1) + row_bytes;
  if (image.step < row_bytes || image.data._length < needed)
    throw Error(what + encoding + " frame of " + std::to_string(width) + "x" +
                std::to_string(height) + " needs step >= " + std::to_string(row_bytes) +
                " and " + std::to_string(needed) + " data bytes, got step " +
                std::to_string(image.step) + " and " + std::to_string(image.data._length) +
                " bytes");
  // Wraps the loaned sample's pixels; the conversion or clone below makes the copy we keep.
  const cv::Mat view(height, width, channels == 1 ? CV_8UC1 : CV_8UC3, image.data._buffer,
                     image.step);
  if (encoding == "rgb8") {
    cv::Mat bgr;
    cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);
    return bgr;
  }
  return view.clone();
}

}  // namespace bearnav::ros2
