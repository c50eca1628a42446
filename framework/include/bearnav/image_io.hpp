#pragma once
#include <filesystem>
#include <opencv2/core.hpp>

#include "bearnav/export.hpp"

namespace bearnav {

// Smaller images hold no feature a detector could use, and OpenCV's filters assert on them.
inline constexpr int kMinImageSide = 8;

// Reads an image as 8-bit greyscale; throws Error naming the file when it is missing, not a regular
// file, not an image OpenCV can decode, over 2^30 pixels or under kMinImageSide in either direction.
BEARNAV_API cv::Mat read_gray_image(const std::filesystem::path& file);
// Writes through a temporary file and a rename, so a reader never sees half an image.
BEARNAV_API void write_image_atomically(const std::filesystem::path& file, const cv::Mat& image);
// Greyscale 8-bit view of any 8-bit image (1, 3 or 4 channels).
BEARNAV_API cv::Mat to_gray(const cv::Mat& image);
// The greyscale image scaled to `width` pixels, aspect kept; empty when width <= 0 or no image.
BEARNAV_API cv::Mat make_thumbnail(const cv::Mat& image, int width);

}  // namespace bearnav
