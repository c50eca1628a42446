#pragma once
#include <opencv2/core.hpp>
#include <vector>

#include "bearnav/plugin.hpp"

namespace bearnav {

// What the matcher needs to know about a descriptor, declared by the plugin that computes it.
struct DescriptorInfo {
  int norm = cv::NORM_HAMMING;  // cv::NORM_HAMMING or cv::NORM_L2
  int type = CV_8U;             // element type of the descriptor matrix (CV_8U, CV_32F)
  int length = 32;              // elements per descriptor (bytes for CV_8U)
};

// A feature frontend in the manner of cv::Feature2D: detection and description are separate so any
// detector can be paired with any descriptor in the config. A plugin implements one or both halves
// and says which through can_detect()/can_describe().
class BEARNAV_API FeatureFrontend : public Plugin {
 public:
  ~FeatureFrontend() override;

  virtual bool can_detect() const = 0;
  virtual bool can_describe() const = 0;

  // `image` is 8-bit greyscale. Implementations may keep state between frames (adaptive thresholds).
  virtual void detect(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints);

  // May drop keypoints it cannot describe (too close to the border); descriptors has one row per
  // remaining keypoint, of type and length descriptor_info().
  virtual void compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
                       cv::Mat& descriptors);

  // For plugins that share work between the halves (an image pyramid); the default runs both.
  virtual void detect_and_compute(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
                                  cv::Mat& descriptors);

  virtual DescriptorInfo descriptor_info() const;

  // Pixels from the image border within which compute() drops keypoints; the pipeline passes it to
  // the detector, so that a detector trimming to a feature count does not spend it on corners the
  // descriptor throws away.
  virtual int descriptor_border() const { return 0; }
  // Keypoints closer than `pixels` to the border are not to be returned by detect().
  virtual void set_detection_border(int pixels) { (void)pixels; }

  // Forgets what was carried over from earlier frames (an adaptive threshold), so that the next
  // image is processed as if it were the first.
  virtual void reset() {}
};

}  // namespace bearnav
