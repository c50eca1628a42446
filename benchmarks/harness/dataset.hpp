#pragma once
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace bearnav::bench {

struct ImagePair {
  int map_image = 0;   // index into Dataset::images
  int view_image = 0;
  int shift_px = 0;    // ground truth: x_view - x_map
  std::string place, map_session, view_session;
};

// A pair set in the layout of ../shared/datasets/README.md, fully loaded and checked.
struct Dataset {
  std::string name;
  std::filesystem::path folder;
  double tolerance_px = 35.0;
  std::vector<std::string> image_paths;  // relative to folder, as pairs.csv names them
  std::vector<cv::Mat> images;           // 8-bit greyscale
  std::vector<ImagePair> pairs;
};

// Throws Error naming the file (and line and column for pairs.csv) on anything unusable: a missing
// folder or file, a missing column, a bad shift, an unreadable image, map and view heights differing.
Dataset load_dataset(const std::filesystem::path& folder);

}  // namespace bearnav::bench
