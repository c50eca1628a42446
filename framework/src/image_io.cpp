#include "bearnav/image_io.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include "bearnav/error.hpp"

namespace fs = std::filesystem;

namespace bearnav {

cv::Mat read_gray_image(const fs::path& file) {
  std::error_code error;
  if (!fs::is_regular_file(file, error)) throw Error(file.string() + ": no such image file");
  cv::Mat image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (image.empty())
    throw Error(file.string() + ": not an image OpenCV can read (expected PNG, JPEG, PGM, ...)");
  return image;
}

void write_image_atomically(const fs::path& file, const cv::Mat& image) {
  const fs::path temp = file.parent_path() / ("." + file.filename().string() + ".tmp-" +
                                              std::to_string(::getpid()) + file.extension().string());
  bool written = false;
  try {
    written = cv::imwrite(temp.string(), image);
  } catch (const cv::Exception& e) {
    throw Error(file.string() + ": cannot write the image: " + e.msg);
  }
  if (!written) throw Error(file.string() + ": cannot write the image (is the folder writable?)");
  std::error_code error;
  fs::rename(temp, file, error);
  if (error) {
    fs::remove(temp, error);
    throw Error(file.string() + ": cannot write the image: " + error.message());
  }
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
