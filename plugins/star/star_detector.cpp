// STAR keypoints: CenSurE (Agrawal, Konolige and Blas, "CenSurE: Center Surround Extremas for
// Realtime Feature Detection and Matching", ECCV 2008) in the form OpenCV contrib's StarDetector
// computes them, which the published STAR+BRIEF baselines on bearnav's datasets used. Each
// filter is a star, the sum of an upright square and a 45-degree square (a diamond), and the
// response at a scale is the mean of an inner star minus the mean of the ring out to a star twice
// its size; keypoints are the extrema of the best scale's response over 5x5 tiles that are not on
// a line (the Harris-like tests of the paper on the response and on the scale map). Detection only:
// pair it with a descriptor such as brief. tests/conformance checks it against OpenCV's output.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <opencv2/features2d.hpp>
#include <vector>

#include "bearnav/error.hpp"
#include "bearnav/features.hpp"
#include "bearnav/params.hpp"

namespace {

// Star half-sizes n (upright square of side 2n + 1, diamond of radius n + n / 2), and the
// (outer, inner) pairs of indices into them whose difference is a response: inner is half of
// outer, from 2/1 up to 128/64; OpenCV's tables.
constexpr std::array<int, 17> kSizes = {1, 2, 3, 4, 6, 8, 11, 12, 16, 22, 23, 32, 45, 46, 64, 90, 128};
constexpr std::array<std::array<int, 2>, 12> kPairs = {{{1, 0}, {3, 1}, {4, 2}, {5, 3}, {7, 4},
                                                       {8, 5}, {9, 6}, {11, 8}, {13, 10}, {14, 11},
                                                       {15, 12}, {16, 14}}};

struct StarParams {
  int max_size = 45;
  float response_threshold = 30;
  int line_threshold_projected = 10;
  int line_threshold_binarized = 8;
  int suppress_nonmax_size = 5;
};

// Sums over upright boxes and over diamonds |dx| + |dy| <= t, each from one prefix-sum table:
// the diamond is an upright square in the coordinates u = x + y, v = x - y.
class StarSums {
 public:
  void assign(const cv::Mat& image) {
    width_ = image.cols;
    height_ = image.rows;
    box_stride_ = width_ + 1;
    box_.assign(static_cast<std::size_t>(height_ + 1) * box_stride_, 0u);
    side_ = width_ + height_;  // u in [0, w + h - 1), v + h - 1 likewise
    diamond_.assign(static_cast<std::size_t>(side_ + 1) * (side_ + 1), 0u);
    for (int y = 0; y < height_; ++y) {
      const unsigned char* row = image.ptr<unsigned char>(y);
      std::uint32_t running = 0;
      for (int x = 0; x < width_; ++x) {
        running += row[x];
        box_[(y + 1) * box_stride_ + x + 1] = box_[y * box_stride_ + x + 1] + running;
        diamond_[(x + y + 1) * (side_ + 1) + (x - y + height_ - 1) + 1] = row[x];
      }
    }
    // Prefix sums of the rotated image: entry (a, b) sums u < a, v < b.
    for (int a = 1; a <= side_; ++a) {
      std::uint32_t* here = diamond_.data() + a * (side_ + 1);
      const std::uint32_t* above = here - (side_ + 1);
      std::uint32_t running = 0;
      for (int b = 1; b <= side_; ++b) {
        running += here[b];
        here[b] = above[b] + running;
      }
    }
  }

  // Sum of the star of half-size n at (x, y): square and diamond, the pixels both hold counted
  // twice, as in OpenCV.
  std::int32_t star(int x, int y, int n) const {
    const int t = n + n / 2;
    const std::uint32_t* top = box_.data() + (y - n) * box_stride_;
    const std::uint32_t* bottom = box_.data() + (y + n + 1) * box_stride_;
    const std::uint32_t square = bottom[x + n + 1] - bottom[x - n] - top[x + n + 1] + top[x - n];
    const int u = x + y, v = x - y + height_ - 1;
    const std::size_t stride = side_ + 1;
    const std::uint32_t* low = diamond_.data() + (u - t) * stride;
    const std::uint32_t* high = diamond_.data() + (u + t + 1) * stride;
    const std::uint32_t diamond = high[v + t + 1] - high[v - t] - low[v + t + 1] + low[v - t];
    return static_cast<std::int32_t>(square + diamond);
  }

 private:
  int width_ = 0, height_ = 0, side_ = 0;
  std::size_t box_stride_ = 1;
  std::vector<std::uint32_t> box_, diamond_;
};

inline int star_area(int n) {
  const int t = n + n / 2;
  return (2 * n + 1) * (2 * n + 1) + t * t + (t + 1) * (t + 1);
}

class StarDetector final : public bearnav::FeatureFrontend {
 public:
  explicit StarDetector(const StarParams& params) : params_(params) {}

  bool can_detect() const override { return true; }
  bool can_describe() const override { return false; }
  void set_detection_border(int pixels) override { border_ = pixels; }

  void detect(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints) override {
    if (!image.empty() && image.type() != CV_8UC1)
      throw bearnav::Error("star: expected an 8-bit greyscale image, got OpenCV type " +
                           std::to_string(image.type()));
    keypoints.clear();
    const int margin = compute_responses(image);
    if (margin < 0) return;
    suppress_nonmax(margin, keypoints);
    if (border_ > 0) cv::KeyPointsFilter::runByImageBorder(keypoints, image.size(), border_);
  }

 private:
  // Fills responses_ and sizes_ (the best scale's response and outer half-size, 0 within the
  // margin of the largest star) and returns that margin; -1 when no pattern fits.
  int compute_responses(const cv::Mat& image) {
    const int rows = image.rows, cols = image.cols;
    // Patterns up to the first whose outer star reaches max_size, as long as the next one's
    // diamond fits the image (OpenCV's rule).
    int patterns = 0;
    while (patterns < static_cast<int>(kPairs.size())) {
      const int outer = kSizes[kPairs[patterns][0]];
      const bool next_fits =
          patterns + 1 < static_cast<int>(kPairs.size()) &&
          kSizes[kPairs[patterns + 1][0]] + kSizes[kPairs[patterns + 1][0]] / 2 < std::min(rows, cols);
      if (outer >= params_.max_size || !next_fits) break;
      ++patterns;
    }
    if (patterns < static_cast<int>(kPairs.size())) ++patterns;
    const int largest = kSizes[kPairs[patterns - 1][0]];
    const int margin = largest + largest / 2;
    responses_.create(rows, cols, CV_32F);
    sizes_.create(rows, cols, CV_16S);
    responses_.setTo(0);
    sizes_.setTo(0);
    if (rows <= 2 * margin || cols <= 2 * margin) return -1;
    sums_.assign(image);

    std::array<float, kPairs.size()> inner_weight{}, outer_weight{};
    for (int p = 0; p < patterns; ++p) {
      const int inner = star_area(kSizes[kPairs[p][1]]);
      inner_weight[p] = 1.0f / static_cast<float>(inner);
      outer_weight[p] = 1.0f / static_cast<float>(star_area(kSizes[kPairs[p][0]]) - inner);
    }
    const int used = kPairs[patterns - 1][0] + 1;
    // The scale map holds the outer half-size of the best pattern, negated for the smallest and
    // the largest (OpenCV's marking of the ends of the scale range), so that the size test of the
    // suppression rejects extrema at either end, whose scale is not bracketed.
    std::array<int, kPairs.size()> scale_label{};
    for (int p = 0; p < patterns; ++p) {
      const int outer = kPairs[p][0];
      scale_label[p] = outer <= 1 || outer == used - 1 ? -kSizes[outer] : kSizes[outer];
    }
    std::array<std::int32_t, kSizes.size()> star{};
    for (int y = margin; y < rows - margin; ++y) {
      float* response = responses_.ptr<float>(y);
      std::int16_t* size = sizes_.ptr<std::int16_t>(y);
      for (int x = margin; x < cols - margin; ++x) {
        for (int i = 0; i < used; ++i) star[i] = sums_.star(x, y, kSizes[i]);
        float best = 0.0f;
        int best_size = 0;
        for (int p = 0; p < patterns; ++p) {
          const std::int32_t inner = star[kPairs[p][1]];
          const std::int32_t ring = star[kPairs[p][0]] - inner;
          const float value = static_cast<float>(inner) * inner_weight[p] -
                              static_cast<float>(ring) * outer_weight[p];
          if (std::abs(value) > std::abs(best)) {
            best = value;
            best_size = scale_label[p];
          }
        }
        response[x] = best;
        size[x] = static_cast<std::int16_t>(best_size);
      }
    }
    return margin;
  }

  // The paper's line test, on a grid of 9 x 9 samples sz/4 apart: the second-moment matrix of the
  // response's gradient, and of the binarised "scale is sz" map's, must not be elongated.
  bool on_a_line(cv::Point at) const {
    const int size = sizes_.at<std::int16_t>(at);
    const int step = size / 4, radius = step * 4;
    float xx = 0, yy = 0, xy = 0;
    int bxx = 0, byy = 0, bxy = 0;
    for (int y = at.y - radius; y <= at.y + radius; y += step) {
      const float* r = responses_.ptr<float>(y);
      const float* up = responses_.ptr<float>(y - 1);
      const float* down = responses_.ptr<float>(y + 1);
      for (int x = at.x - radius; x <= at.x + radius; x += step) {
        const float gx = r[x + 1] - r[x - 1], gy = down[x] - up[x];
        xx += gx * gx;
        yy += gy * gy;
        xy += gx * gy;
      }
    }
    if ((xx + yy) * (xx + yy) >= params_.line_threshold_projected * (xx * yy - xy * xy)) return true;
    for (int y = at.y - radius; y <= at.y + radius; y += step) {
      const std::int16_t* s = sizes_.ptr<std::int16_t>(y);
      const std::int16_t* up = sizes_.ptr<std::int16_t>(y - 1);
      const std::int16_t* down = sizes_.ptr<std::int16_t>(y + 1);
      for (int x = at.x - radius; x <= at.x + radius; x += step) {
        const int gx = (s[x + 1] == size) - (s[x - 1] == size);
        const int gy = (down[x] == size) - (up[x] == size);
        bxx += gx * gx;
        byy += gy * gy;
        bxy += gx * gy;
      }
    }
    return (bxx + byy) * (bxx + byy) >= params_.line_threshold_binarized * (bxx * byy - bxy * bxy);
  }

  // Whether `at` is the strict extremum (sign +1: maximum, -1: minimum) of its neighbourhood.
  bool is_extremum(cv::Point at, float value, int sign, int reach) const {
    for (int y = at.y - reach; y <= at.y + reach; ++y) {
      const float* r = responses_.ptr<float>(y);
      for (int x = at.x - reach; x <= at.x + reach; ++x)
        if ((x != at.x || y != at.y) && sign * r[x] >= sign * value) return false;
    }
    return true;
  }

  // Per tile of suppress_nonmax_size/2 + 1 pixels, its maximum above the threshold and its minimum
  // below minus the threshold, each kept when it is the extremum of the square of that reach
  // around it, its scale is at least 4 and it is not on a line. OpenCV gives a minimum the
  // response of its tile's maximum (or the threshold when the tile has none); kept for
  // compatibility, so the response of dark-blob keypoints is not their own.
  void suppress_nonmax(int margin, std::vector<cv::KeyPoint>& keypoints) const {
    const int reach = params_.suppress_nonmax_size / 2;
    const int rows = responses_.rows, cols = responses_.cols;
    for (int y = margin; y < rows - margin; y += reach + 1)
      for (int x = margin; x < cols - margin; x += reach + 1) {
        float max_value = params_.response_threshold, min_value = -params_.response_threshold;
        cv::Point max_at(-1, -1), min_at(-1, -1);
        const int end_y = std::min(y + reach, rows - margin - 1);
        const int end_x = std::min(x + reach, cols - margin - 1);
        for (int ty = y; ty <= end_y; ++ty) {
          const float* r = responses_.ptr<float>(ty);
          for (int tx = x; tx <= end_x; ++tx) {
            if (max_value < r[tx]) {
              max_value = r[tx];
              max_at = {tx, ty};
            } else if (min_value > r[tx]) {
              min_value = r[tx];
              min_at = {tx, ty};
            }
          }
        }
        for (const auto& [at, value, sign] :
             {std::make_tuple(max_at, max_value, 1), std::make_tuple(min_at, min_value, -1)}) {
          if (at.x < 0 || !is_extremum(at, value, sign, reach)) continue;
          const int size = sizes_.at<std::int16_t>(at);
          if (size >= 4 && !on_a_line(at))
            keypoints.emplace_back(static_cast<float>(at.x), static_cast<float>(at.y),
                                   static_cast<float>(size), -1.0f, max_value);
        }
      }
  }

  StarParams params_;
  int border_ = 0;
  StarSums sums_;
  cv::Mat responses_, sizes_;
};

bearnav::Plugin* create_star(const nlohmann::json& values) {
  const bearnav::Params params(values);
  StarParams star;
  star.max_size = params.integer_in("max_size", 2, 128);
  star.response_threshold = static_cast<float>(params.integer_in("response_threshold", 0, 255));
  star.line_threshold_projected = params.integer_in("line_threshold_projected", 0, 1000);
  star.line_threshold_binarized = params.integer_in("line_threshold_binarized", 0, 1000);
  star.suppress_nonmax_size = params.integer_in("suppress_nonmax_size", 1, 31);
  return new StarDetector(star);
}

const bearnav::PluginDescriptor kStarDescriptor{
    bearnav::kPluginAbiVersion,
    "star",
    bearnav::PluginKind::Feature,
    "1.0.0",
    "STAR / CenSurE keypoints (Agrawal et al. 2008) as OpenCV contrib's StarDetector computes "
    "them; detection only, pair it with a descriptor such as brief",
    R"({
      "max_size": 45,                  // largest outer star half-size used (OpenCV: maxSize)
      "response_threshold": 30,        // |inner mean - ring mean| in grey levels
      "line_threshold_projected": 10,  // line test on the response's gradient
      "line_threshold_binarized": 8,   // line test on the scale map
      "suppress_nonmax_size": 5        // non-maximum suppression square
    })",
    &create_star,
};

}  // namespace

BEARNAV_EXPORT_PLUGIN(kStarDescriptor)
