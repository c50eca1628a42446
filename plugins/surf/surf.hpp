#pragma once
// SURF (Bay, Ess, Tuytelaars, Van Gool, "Speeded-Up Robust Features", CVIU 2008), independent of
// the plugin glue so that it can be used and tested on its own.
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
  int threads = 1;
};

// Integral image in unsigned 32-bit arithmetic: a box sum is a difference of four entries, and
// modular wrap-around cancels in that difference, so it is exact for any image whose boxes hold
// less than 2^32 (any 8-bit box below 16.8 megapixels), however large the whole image is.
class IntegralImage {
 public:
  explicit IntegralImage(const cv::Mat& gray8);

  int width() const { return width_; }
  int height() const { return height_; }
  std::ptrdiff_t stride() const { return stride_; }
  // Entry (y, x) is the sum of the pixels above and left of pixel (y, x); 0 <= y <= height.
  const std::uint32_t* row(int y) const { return data_.data() + y * stride_; }

  // Haar wavelet responses of side `size` (even) centred on the pixel corner (y, x), with boxes
  // clipped to the image so that samples near the border still count what is inside.
  void haar(int y, int x, int size, float& dx, float& dy) const;

 private:
  int width_ = 0;
  int height_ = 0;
  std::ptrdiff_t stride_ = 1;
  std::vector<std::uint32_t> data_;
};

// Filter side of detection layer `layer` (0 .. layers + 1) in `octave`: 9, 15, 21, ... in the
// first octave, doubled (with the sampling step) in each next one.
int filter_size(int octave, int layer);

// Keypoints with response (Hessian determinant) above `threshold`, in OpenCV's conventions: size
// is the filter side in pixels (scale 1.2 * size / 9), angle -1, octave, class_id the sign of
// the Laplacian (+1 dark blob on bright ground, -1 bright blob).
std::vector<cv::KeyPoint> detect(const IntegralImage& integral, const Options& options,
                                 double threshold);

// Sets the angle (degrees, clockwise in image coordinates, 0..360) of keypoints whose angle is
// negative from the dominant direction of Haar responses in a sliding 60-degree window.
void assign_orientations(const IntegralImage& integral, std::vector<cv::KeyPoint>& keypoints,
                         int threads);

// One CV_32F row of 64 (128 when extended) unit-length values per keypoint; upright ignores the
// keypoint angles and describes in image axes.
cv::Mat describe(const IntegralImage& integral, const std::vector<cv::KeyPoint>& keypoints,
                 bool upright, bool extended, int threads);

inline int descriptor_length(bool extended) { return extended ? 128 : 64; }

}  // namespace bearnav::surf
