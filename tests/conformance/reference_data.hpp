#pragma once
// The reference outputs of OpenCV contrib's detectors in ../shared/reference/opencv-features and
// the images they were computed on.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace bearnav::test {

struct ReferenceImage {
  std::string name;  // as the reference files are named, e.g. "michigan-p01-m06"
  cv::Mat image;     // 8-bit greyscale
};

struct ReferenceFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

// The folder, or empty (with the reason in `why`) when the shared data is not beside the checkout.
std::filesystem::path opencv_reference_dir(std::string* why);

// The three reference images; throws when a file named by the reference README is missing.
std::vector<ReferenceImage> reference_images(const std::filesystem::path& dir);

// <dir>/<image>.<suffix>.yml.gz
ReferenceFeatures read_reference(const std::filesystem::path& dir, const std::string& image,
                                 const std::string& suffix);

}  // namespace bearnav::test

// Skips the current test, naming the missing folder, when the reference data is absent.
#define BEARNAV_REQUIRE_OPENCV_REFERENCE(dir)                                  \
  std::string why_absent;                                                      \
  const std::filesystem::path dir = ::bearnav::test::opencv_reference_dir(&why_absent); \
  if (dir.empty()) GTEST_SKIP() << why_absent
