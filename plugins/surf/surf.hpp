#pragma once
// SURF (Bay, Ess, Tuytelaars, Van Gool, "Speeded-Up Robust Features", CVIU 2008) with the
// conventions of OpenCV contrib's implementation (xfeatures2d), which the original teach-and-repeat
// system and its maps used: its filter shapes, sampling grid, responses, orientation and descriptor
// sampling, so that keypoints and descriptors agree with OpenCV's (tests/surf checks them against
// OpenCV's own output). Independent of the plugin glue so that it can be tested on its own.
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace bearnav::surf {

struct Options {
  double hessian_threshold = 100.0;
  int octaves = 4;
  // Detection layers per octave, as OpenCV counts them: each octave evaluates layers + 2 filter
  // sizes so that every detection layer has a neighbour above and below for the 3x3x3 test.
  int layers = 3;
  bool upright = false;
  bool extended = false;
  // Work is split over OpenCV's thread pool (no threads are started per call).
  int threads = 1;
  // OpenCV samples every pixel of a keypoint's descriptor window, (20 + 1) * 1.2 * size / 9
  // pixels wide: exact, but a large keypoint costs as much as a hundred small ones. false
  // samples windows of 63 pixels and more (keypoints from size 23; upright: 84 pixels, size 30)
  // on a pyramid level instead.
  bool exact_windows = false;
};

// Integral image in unsigned 32-bit arithmetic: a box sum is a difference of four entries, and
// modular wrap-around cancels in that difference, so it is exact for any image whose boxes hold
// less than 2^32 (any 8-bit box below 16.8 megapixels), however large the whole image is.
class IntegralImage {
 public:
  IntegralImage() = default;
  // Recomputes for `gray8`, keeping the storage of earlier images.
  void assign(const cv::Mat& gray8);

  int width() const { return width_; }
  int height() const { return height_; }
  std::ptrdiff_t stride() const { return stride_; }
  // Entry (y, x) is the sum of the pixels above and left of pixel (y, x); 0 <= y <= height.
  const std::uint32_t* row(int y) const { return data_.data() + y * stride_; }

 private:
  int width_ = 0;
  int height_ = 0;
  std::ptrdiff_t stride_ = 1;
  std::vector<std::uint32_t> data_;
};

// Filter side of layer `layer` (0 .. layers + 1) in `octave`: 9, 15, 21, ... in the first octave,
// doubled (with the sampling step) in each next one.
inline int filter_size(int octave, int layer) { return (9 + 6 * layer) << octave; }

inline int descriptor_length(bool extended) { return extended ? 128 : 64; }

// One cell of an area-averaging resize: whole source samples [first, last) weighted `whole`, and
// samples first - 1 and last weighted `before` and `after` (0: not counted).
struct AreaCell {
  int first, last;
  float whole, before, after;
};

// What describing one keypoint needs, kept for the next one.
struct PatchWorkspace {
  std::vector<unsigned char> row;
  std::vector<int> running;
  std::vector<AreaCell> cells;
  cv::Mat window, patch;
};

// One SURF extractor with the buffers it reuses from frame to frame. Not thread-safe: one
// extractor per caller.
class Extractor {
 public:
  explicit Extractor(const Options& options) : options_(options) {}

  // The image the next calls work on; it must stay alive and unchanged until the next set_image.
  void set_image(const cv::Mat& gray8);

  // Keypoints with response (Hessian determinant) above `threshold`, sorted by decreasing
  // response, in OpenCV's conventions: size the rounded interpolated filter side, angle -1,
  // octave, class_id the sign of the Laplacian (+1 dark blob on bright ground, -1 bright blob).
  void detect(double threshold, std::vector<cv::KeyPoint>& keypoints);

  // Sets every keypoint's angle (degrees, 0..360: the dominant direction of Haar responses for
  // oriented SURF, 270 for upright SURF, which OpenCV describes in that frame) and drops those
  // that cannot be oriented or described (no Haar sample of the orientation fits the image).
  void orient(std::vector<cv::KeyPoint>& keypoints);

  // One CV_32F row of 64 (128 when extended) unit-length values per keypoint, in the frame of
  // the keypoint's angle (orient() first).
  void describe(const std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors);

 private:
  void sample_patch(const cv::KeyPoint& keypoint, PatchWorkspace& work) const;
  void sample_patch_from_pyramid(const cv::KeyPoint& keypoint, int side,
                                 PatchWorkspace& work) const;

  Options options_;
  cv::Mat image_;
  std::vector<cv::Mat> pyramid_;  // the image, then halved by area averaging
  IntegralImage integral_;
  std::vector<float> responses_;
  std::vector<std::vector<cv::KeyPoint>> found_;
  std::vector<unsigned char> keep_;
  std::vector<PatchWorkspace> workspaces_;
};

}  // namespace bearnav::surf
