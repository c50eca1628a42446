#include "bearnav/synthetic.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "bearnav/random.hpp"

namespace bearnav {
namespace {

// Integers in [lo, hi], identical on every platform.
class Random {
 public:
  explicit Random(std::uint64_t seed) : generator_(seed) {}
  int uniform(int lo, int hi) { return lo + static_cast<int>(generator_.next() % (hi - lo + 1)); }

 private:
  SplitMix64 generator_;
};

}  // namespace

cv::Mat procedural_texture(cv::Size size, std::uint32_t seed) {
  Random random(seed);
  // Value noise at several scales gives the blotchy large-scale structure of foliage and facades.
  cv::Mat accumulated(size, CV_32F, cv::Scalar(0));
  for (int cell = 64; cell >= 4; cell /= 2) {
    cv::Mat coarse(size.height / cell + 2, size.width / cell + 2, CV_32F);
    for (int r = 0; r < coarse.rows; ++r)
      for (int c = 0; c < coarse.cols; ++c)
        coarse.at<float>(r, c) = static_cast<float>(random.uniform(0, 1000)) / 1000.f;
    cv::Mat fine;
    cv::resize(coarse, fine, cv::Size(coarse.cols * cell, coarse.rows * cell), 0, 0,
               cv::INTER_CUBIC);
    accumulated += fine(cv::Rect(0, 0, size.width, size.height)) * (cell / 64.0f + 0.15f);
  }
  cv::Mat texture;
  cv::normalize(accumulated, texture, 30, 220, cv::NORM_MINMAX, CV_8U);

  // Solid shapes add the corners and edges that keypoint detectors respond to. Each draw is its
  // own statement: the order in which a call's arguments are evaluated is up to the compiler, and
  // these follow the order GCC chose when the published figures were made (right to left).
  const int shapes = size.area() / 900;
  for (int i = 0; i < shapes; ++i) {
    const int centre_y = random.uniform(0, size.height - 1);
    const int centre_x = random.uniform(0, size.width - 1);
    const cv::Point centre(centre_x, centre_y);
    const cv::Scalar shade(random.uniform(0, 255));
    const int extent = random.uniform(3, std::max(4, std::min(size.width, size.height) / 12));
    switch (random.uniform(0, 2)) {
      case 0:
        cv::rectangle(texture, centre, centre + cv::Point(extent, random.uniform(3, extent)),
                      shade, cv::FILLED);
        break;
      case 1:
        cv::circle(texture, centre, extent / 2, shade, cv::FILLED, cv::LINE_8);
        break;
      default: {
        const int thickness = random.uniform(1, 3);
        const int dy = random.uniform(-extent, extent);
        const int dx = random.uniform(-extent, extent);
        cv::line(texture, centre, centre + cv::Point(dx, dy), shade, thickness, cv::LINE_8);
      }
    }
  }
  cv::GaussianBlur(texture, texture, cv::Size(3, 3), 0.8);
  return texture;
}

SyntheticPair synthetic_pair(cv::Size size, int shift_px, std::uint32_t seed) {
  const int margin = std::abs(shift_px);
  const cv::Mat panorama = procedural_texture(cv::Size(size.width + 2 * margin, size.height), seed);
  // A scene point at map column x lies at panorama column margin + x; in the view it must appear
  // at column x + shift_px, so the view's crop starts shift_px further left.
  SyntheticPair pair;
  pair.shift_px = shift_px;
  pair.map = panorama(cv::Rect(margin, 0, size.width, size.height)).clone();
  cv::Mat view = panorama(cv::Rect(margin - shift_px, 0, size.width, size.height)).clone();
  cv::Mat noise(size, CV_16S);
  cv::RNG rng(seed ^ 0x5bd1e995u);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4);
  cv::Mat view16;
  view.convertTo(view16, CV_16S, 0.9, 25);
  view16 += noise;
  view16.convertTo(pair.view, CV_8U);
  return pair;
}

}  // namespace bearnav
