#include "bearnav/image_io.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bearnav/error.hpp"
#include "bearnav/file_io.hpp"

namespace fs = std::filesystem;

namespace bearnav {

cv::Mat read_gray_image(const fs::path& file) {
  require_regular_file(file, "image file");
  cv::Mat image;
  try {
    image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    // OpenCV refuses, by assertion, headers that promise more than 2^30 pixels.
    const bool too_large = e.err.find("CV_IO_MAX_IMAGE_PIXELS") != std::string::npos;
    throw Error(file.string() + ": " +
                (too_large ? "larger than OpenCV's limit of 2^30 pixels"
                           : "not an image OpenCV can read: " + e.err));
  }
  if (image.empty())
    throw Error(file.string() + ": not an image OpenCV can read (expected PNG, JPEG, PGM, ...)");
  if (image.rows < kMinImageSide || image.cols < kMinImageSide)
    throw Error(file.string() + ": " + std::to_string(image.cols) + "x" +
                std::to_string(image.rows) + " pixels; expected at least " +
                std::to_string(kMinImageSide) + " in each direction");
  return image;
}

void write_image_atomically(const fs::path& file, const cv::Mat& image) {
  write_file_atomically(file, [&](const fs::path& temp) {
    if (!cv::imwrite(temp.string(), image))
      throw Error(file.string() + ": cannot write the image (is the folder writable?)");
  });
}

cv::Mat to_gray(const cv::Mat& image) {
  if (image.empty() || image.depth() != CV_8U)
    throw Error("expected a non-empty 8-bit image");
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return gray;
}

cv::Mat make_thumbnail(const cv::Mat& image, int width) {
  if (width <= 0 || image.empty()) return {};
  const cv::Mat gray = to_gray(image);
  const int height = std::max(1, static_cast<int>(std::lround(double(gray.rows) * width / gray.cols)));
  cv::Mat thumbnail;
  cv::resize(gray, thumbnail, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return thumbnail;
}

}  // namespace bearnav
