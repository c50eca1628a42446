// The ros2 robot's sensor_msgs/Image decoding, on messages as a peer could send them:
//   u16 camera width | u16 camera height | u8 flags | u32 width | u32 height | u32 step |
//   u8 encoding | rest: pixel data
// Flag bit 0 gives the frame the camera's size (so decoding gets past the size check); the camera
// is kept within what the plugin's config accepts (1..16384 px). Every refusal must be an Error.
#include <string>
#include <vector>

#include "bearnav/error.hpp"
#include "fuzz_support.hpp"
#include "image_decoding.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace bearnav::fuzz;
  bearnav::CameraInfo camera;
  camera.width = 1 + take<std::uint16_t>(data, size) % 16384;
  camera.height = 1 + take<std::uint16_t>(data, size) % 16384;
  camera.horizontal_fov_rad = 1.0;
  const auto flags = take<std::uint8_t>(data, size);
  sensor_msgs_msg_dds__Image_ image{};
  image.width = take<std::uint32_t>(data, size);
  image.height = take<std::uint32_t>(data, size);
  if (flags & 1) {
    image.width = static_cast<std::uint32_t>(camera.width);
    image.height = static_cast<std::uint32_t>(camera.height);
  }
  image.step = take<std::uint32_t>(data, size);
  static const char* const kEncodings[] = {"mono8", "rgb8", "bgr8", "bgra8", "", "16UC1"};
  std::string encoding = kEncodings[take<std::uint8_t>(data, size) % 6];
  image.encoding = encoding.data();
  // A copy of exactly the remaining bytes, so that reading past them is caught.
  std::vector<std::uint8_t> pixels(data, data + size);
  image.data._buffer = pixels.empty() ? nullptr : pixels.data();
  image.data._length = static_cast<std::uint32_t>(pixels.size());
  image.data._maximum = image.data._length;
  try {
    bearnav::ros2::decode_image(image, camera, "/camera/image_raw");
  } catch (const bearnav::Error&) {
  }
  return 0;
}
