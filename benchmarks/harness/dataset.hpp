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
  int line = 0;        // in pairs.csv, for messages
};

// A pair set in the layout of ../shared/datasets/README.md, fully loaded and checked.
struct Dataset {
  std::string name;
  std::filesystem::path folder;
  double tolerance_px = 35.0;
  cv::Size image_size{1024, 384};        // dataset.json's "image_size" if given; only for planning
  std::vector<std::string> image_paths;  // relative to folder, as pairs.csv names them
  std::vector<std::string> image_origins;  // "pairs.csv: line N: column C" that first names each
  std::vector<cv::Mat> images;           // 8-bit greyscale; empty until read
  std::vector<ImagePair> pairs;
};

// Throws Error naming the file (and line and column for pairs.csv) on anything unusable: a missing
// folder or file, a missing column, a bad shift, an unreadable image, map and view heights differing.
// Without `read_all_images` only dataset.json and pairs.csv are read, so that a shard of a large set
// reads just the images it needs (read_images) and a merge none.
Dataset load_dataset(const std::filesystem::path& folder, bool read_all_images = true);

// Reads the images marked in `wanted` (indices into image_paths) and checks the pairs whose two
// images are then both read. Throws Error as load_dataset does.
void read_images(Dataset& dataset, const std::vector<bool>& wanted);

}  // namespace bearnav::bench
