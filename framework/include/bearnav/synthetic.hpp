#pragma once
#include <cstdint>
#include <opencv2/core.hpp>

#include "bearnav/export.hpp"

namespace bearnav {

// A procedurally generated, feature-rich greyscale texture (blobs, edges and corners at several
// scales, like an outdoor scene), the same for the same seed on every machine.
BEARNAV_API cv::Mat procedural_texture(cv::Size size, std::uint32_t seed);

// The built-in demo pair: a panorama strip, cropped twice `shift_px` apart, so that a scene point
// at column x of the map image is at column x + shift_px of the view image; the view also gets a
// change of brightness and sensor noise.
struct SyntheticPair {
  cv::Mat map;
  cv::Mat view;
  int shift_px = 0;
};
BEARNAV_API SyntheticPair synthetic_pair(cv::Size size, int shift_px, std::uint32_t seed);

}  // namespace bearnav
