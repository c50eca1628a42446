#include "reference_data.hpp"

#include "bearnav/error.hpp"
#include "bearnav/image_io.hpp"
#include "test_support.hpp"

namespace bearnav::test {

std::filesystem::path opencv_reference_dir(std::string* why) {
  const auto dir = shared_reference_dir("opencv-features");
  if (dir.empty() || shared_datasets_dir().empty())
    *why = "../shared/reference/opencv-features or ../shared/datasets not found beside the "
           "checkout; skipping conformance with OpenCV's output";
  return shared_datasets_dir().empty() ? std::filesystem::path() : dir;
}

std::vector<ReferenceImage> reference_images(const std::filesystem::path& dir) {
  const auto datasets = shared_datasets_dir();
  return {{"spot-courtyard-640x480", read_gray_image(dir / "spot-courtyard-640x480.png")},
          {"michigan-p01-m06", read_gray_image(datasets / "michigan/images/p01/m06.png")},
          {"planetarium-p03-m02", read_gray_image(datasets / "planetarium/images/p03/m02.png")}};
}

ReferenceFeatures read_reference(const std::filesystem::path& dir, const std::string& image,
                                 const std::string& suffix) {
  const auto file = dir / (image + "." + suffix + ".yml.gz");
  cv::FileStorage storage(file.string(), cv::FileStorage::READ);
  if (!storage.isOpened()) throw Error(file.string() + ": cannot be read");
  ReferenceFeatures features;
  cv::read(storage["keypoints"], features.keypoints);
  storage["descriptors"] >> features.descriptors;
  if (features.keypoints.empty() || features.descriptors.rows != int(features.keypoints.size()))
    throw Error(file.string() + ": expected keypoints and one descriptor row per keypoint");
  return features;
}

}  // namespace bearnav::test
