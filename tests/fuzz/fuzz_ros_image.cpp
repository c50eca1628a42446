// The ROS robots' sensor_msgs/Image decoding (decode_ros_image, for ROS 1 and ROS 2 alike), on
// messages as a peer could send them:
//   u16 camera width | u16 camera height | u8 flags | u32 width | u32 height | u32 step |
//   u8 encoding | rest: pixel data
// Flag bit 0 gives the frame the camera's size (so decoding gets past the size check); the camera
// is kept within what the plugin's config accepts (1..16384 px). Every refusal must be an Error.
#include <string>
#include <vector>

#include "bearnav/error.hpp"
#include "fuzz_support.hpp"
#include "bearnav/ros_messages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace bearnav::fuzz;
  bearnav::CameraInfo camera;
  camera.width = 1 + take<std::uint16_t>(data, size) % 16384;
  camera.height = 1 + take<std::uint16_t>(data, size) % 16384;
  camera.horizontal_fov_rad = 1.0;
  const auto flags = take<std::uint8_t>(data, size);
  // The message's fields are 32-bit, as on the wire; the decoder takes them as int.
  std::uint32_t width = take<std::uint32_t>(data, size);
  std::uint32_t height = take<std::uint32_t>(data, size);
  if (flags & 1) {
    width = static_cast<std::uint32_t>(camera.width);
    height = static_cast<std::uint32_t>(camera.height);
  }
  const auto step = take<std::uint32_t>(data, size);
  static const char* const kEncodings[] = {"mono8", "rgb8", "bgr8", "bgra8", "", "16UC1"};
  const std::string encoding = kEncodings[take<std::uint8_t>(data, size) % 6];
  // A copy of exactly the remaining bytes, so that reading past them is caught.
  std::vector<std::uint8_t> pixels(data, data + size);
  try {
    bearnav::decode_ros_image(encoding, static_cast<int>(width), static_cast<int>(height), step,
                              pixels.empty() ? nullptr : pixels.data(), pixels.size(), camera,
                              "image on /camera/image_raw: ");
  } catch (const bearnav::Error&) {
  }
  return 0;
}
