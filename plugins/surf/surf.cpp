#include "surf.hpp"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

namespace bearnav::surf {
namespace {

// Runs work(begin, end, chunk) over `chunks` contiguous parts of [0, count) on OpenCV's thread
// pool (the calling thread alone for one chunk). Chunk k's results concatenated in order of k give
// the single-thread result, whichever thread ran it.
template <class Work>
void run_chunks(int chunks, int count, Work&& work) {
  chunks = std::clamp(chunks, 1, std::max(count, 1));
  auto bound = [&](int k) { return static_cast<int>(static_cast<long long>(count) * k / chunks); };
  if (chunks == 1) {
    work(0, count, 0);
    return;
  }
  cv::parallel_for_(
      cv::Range(0, chunks),
      [&](const cv::Range& range) {
        for (int k = range.start; k < range.end; ++k) work(bound(k), bound(k + 1), k);
      },
      chunks);
}

// A box as the offsets of its four integral-image corners from the entry at the filter's
// top-left corner.
struct Box {
  std::ptrdiff_t top_left, top_right, bottom_left, bottom_right;
};

// Pixels [y0, y1) x [x0, x1) from the filter's top-left pixel.
Box make_box(std::ptrdiff_t stride, int y0, int x0, int y1, int x1) {
  return {y0 * stride + x0, y0 * stride + x1, y1 * stride + x0, y1 * stride + x1};
}

inline std::int32_t box_sum(const std::uint32_t* at, const Box& box) {
  return static_cast<std::int32_t>(at[box.bottom_right] - at[box.top_right] - at[box.bottom_left] +
                                   at[box.top_left]);
}

// The box approximations of the second-order Gaussian derivatives, as OpenCV builds them: the
// paper's 9x9 templates with every box corner scaled to the filter side and rounded, and every
// box weighted by the inverse of its own area.
struct HessianFilter {
  Box xx_outer, xx_middle, yy_outer, yy_middle;
  Box xy_top_left, xy_top_right, xy_bottom_left, xy_bottom_right;
  float xx_weight, xy_weight;
};

HessianFilter make_filter(int size, std::ptrdiff_t stride) {
  // Template coordinate k (0..9 on the 9x9 grid) scaled to `size` and rounded; k * size / 9 is
  // never half-way between integers, so integer rounding is exact.
  auto at = [size](int k) { return (2 * k * size + 9) / 18; };
  const int third = size / 3;  // sides are multiples of 3, so 3 and 6 scale exactly
  HessianFilter f{};
  // Dxx: lobes [0, 3), [3, 6), [6, 9) across x weighted 1, -2, 1, rows [2, 7): the whole
  // [0, 9) minus three times the middle.
  f.xx_outer = make_box(stride, at(2), 0, at(7), size);
  f.xx_middle = make_box(stride, at(2), third, at(7), 2 * third);
  f.yy_outer = make_box(stride, 0, at(2), size, at(7));
  f.yy_middle = make_box(stride, third, at(2), 2 * third, at(7));
  f.xy_top_left = make_box(stride, at(1), at(1), at(4), at(4));
  f.xy_top_right = make_box(stride, at(1), at(5), at(4), at(8));
  f.xy_bottom_left = make_box(stride, at(5), at(1), at(8), at(4));
  f.xy_bottom_right = make_box(stride, at(5), at(5), at(8), at(8));
  f.xx_weight = 1.0f / static_cast<float>(third * (at(7) - at(2)));
  f.xy_weight = 1.0f / static_cast<float>((at(4) - at(1)) * (at(4) - at(1)));
  return f;
}

struct HessianParts {
  float dxx, dyy, dxy;
};

inline HessianParts hessian_parts(const std::uint32_t* at, const HessianFilter& f) {
  const std::int32_t dxx = box_sum(at, f.xx_outer) - 3 * box_sum(at, f.xx_middle);
  const std::int32_t dyy = box_sum(at, f.yy_outer) - 3 * box_sum(at, f.yy_middle);
  const std::int32_t dxy = box_sum(at, f.xy_top_left) + box_sum(at, f.xy_bottom_right) -
                           box_sum(at, f.xy_top_right) - box_sum(at, f.xy_bottom_left);
  return {static_cast<float>(dxx) * f.xx_weight, static_cast<float>(dyy) * f.xx_weight,
          static_cast<float>(dxy) * f.xy_weight};
}

// 0.9 is the paper's relative weight of Dxy that balances the box approximation against the
// Gaussian derivatives it stands for.
inline float hessian_determinant(const HessianParts& p) {
  return p.dxx * p.dyy - 0.81f * p.dxy * p.dxy;
}

// One layer of an octave. OpenCV's grid: octave o samples every step = 2^o pixels; grid point
// (i, j) is the filter whose top-left pixel is (step * (i - margin), step * (j - margin)) with
// margin = (size / 2) / step, so that its centre, step * i + (step - 1) / 2, is the same for
// every layer of the octave.
struct Layer {
  int size = 0;
  int margin = 0;
  HessianFilter filter;
};

// Rows or columns [first, end) of a layer that the 3x3x3 search of its own and its neighbours'
// layers reads: the search in layer k keeps (size of layer k+1 / 2) / step + 1 grid points from
// each edge, and layer l serves the searches in l - 1, l and l + 1.
struct Span {
  int first, end;
};

Span needed_span(int extent, const std::vector<Layer>& layers, int step, int l) {
  const int searched = std::max(1, l - 1);
  const int keep = (layers[searched + 1].size / 2) / step;
  return {keep, extent / step - keep};
}

// The box-filter loop is most of SURF's time; on x86 it is also compiled for AVX2 (twice the lanes
// of the SSE2 baseline), chosen at load time by the CPU that runs it.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
void compute_response_row(const std::uint32_t* first, int step, int count,
                          const HessianFilter& shared_filter, float* out) {
  // A local copy cannot alias the output, so the compiler keeps the offsets in registers and
  // vectorises the unit-step loop.
  const HessianFilter filter = shared_filter;
  if (step == 1) {
    for (int c = 0; c < count; ++c) out[c] = hessian_determinant(hessian_parts(first + c, filter));
  } else {
    for (int c = 0; c < count; ++c)
      out[c] = hessian_determinant(hessian_parts(first + c * step, filter));
  }
}

bool is_local_maximum(const float* below, const float* here, const float* above,
                      std::ptrdiff_t cols) {
  const float value = *here;
  for (std::ptrdiff_t dy = -cols; dy <= cols; dy += cols) {
    for (std::ptrdiff_t dx = -1; dx <= 1; ++dx) {
      if (below[dy + dx] >= value || above[dy + dx] >= value) return false;
      if ((dy != 0 || dx != 0) && here[dy + dx] >= value) return false;
    }
  }
  return true;
}

// Fits a quadratic to the 3x3x3 neighbourhood (Brown and Lowe) and returns the offset of its
// extremum in grid units (x, y, layer); false, as in OpenCV, when an offset exceeds one grid unit
// or all are zero (a singular fit).
bool refine_extremum(const float* below, const float* here, const float* above,
                     std::ptrdiff_t cols, std::array<double, 3>& offset) {
  const double v = here[0];
  const double gx = (here[1] - here[-1]) / 2.0;
  const double gy = (here[cols] - here[-cols]) / 2.0;
  const double gs = (above[0] - below[0]) / 2.0;
  const double hxx = here[1] + here[-1] - 2.0 * v;
  const double hyy = here[cols] + here[-cols] - 2.0 * v;
  const double hss = above[0] + below[0] - 2.0 * v;
  const double hxy = (here[cols + 1] - here[cols - 1] - here[-cols + 1] + here[-cols - 1]) / 4.0;
  const double hxs = (above[1] - above[-1] - below[1] + below[-1]) / 4.0;
  const double hys = (above[cols] - above[-cols] - below[cols] + below[-cols]) / 4.0;
  // Adjugate of the symmetric Hessian.
  const double a00 = hyy * hss - hys * hys;
  const double a01 = hxs * hys - hxy * hss;
  const double a02 = hxy * hys - hxs * hyy;
  const double a11 = hxx * hss - hxs * hxs;
  const double a12 = hxy * hxs - hxx * hys;
  const double a22 = hxx * hyy - hxy * hxy;
  const double det = hxx * a00 + hxy * a01 + hxs * a02;
  if (!(std::abs(det) > 1e-12)) return false;
  offset[0] = -(a00 * gx + a01 * gy + a02 * gs) / det;
  offset[1] = -(a01 * gx + a11 * gy + a12 * gs) / det;
  offset[2] = -(a02 * gx + a12 * gy + a22 * gs) / det;
  return (offset[0] != 0.0 || offset[1] != 0.0 || offset[2] != 0.0) &&
         std::abs(offset[0]) <= 1.0 && std::abs(offset[1]) <= 1.0 && std::abs(offset[2]) <= 1.0;
}

// OpenCV's order: decreasing response, then larger, coarser, lower, further left first, so that
// equal responses still come in one order.
bool stronger(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  if (a.response != b.response) return a.response > b.response;
  if (a.size != b.size) return a.size > b.size;
  if (a.octave != b.octave) return a.octave > b.octave;
  if (a.pt.y != b.pt.y) return a.pt.y > b.pt.y;
  return a.pt.x < b.pt.x;
}

// Scale of a keypoint: the 9x9 filter approximates a Gaussian of sigma 1.2. In float, as OpenCV
// computes it, because window sizes are truncated from it.
inline float keypoint_scale(const cv::KeyPoint& keypoint) { return keypoint.size * 1.2f / 9.0f; }

// The orientation samples: grid points within radius 6 (in units of the scale) weighted with a
// Gaussian of sigma 2.5, as Bay et al. specify and OpenCV samples them.
struct OrientationSample {
  int x, y;
  float weight;
};

const std::vector<OrientationSample>& orientation_samples() {
  static const std::vector<OrientationSample> samples = [] {
    const cv::Mat g = cv::getGaussianKernel(13, 2.5, CV_32F);
    std::vector<OrientationSample> list;
    for (int x = -6; x <= 6; ++x)
      for (int y = -6; y <= 6; ++y)
        if (x * x + y * y <= 36)
          list.push_back({x, y, g.at<float>(x + 6) * g.at<float>(y + 6)});
    return list;
  }();
  return samples;
}

// The dominant direction in degrees: Haar responses of side 4s (rounded to an even number of
// pixels) at the samples, summed in a 60-degree window slid in 5-degree steps over the sample
// directions rounded to whole degrees; the window with the longest sum gives the direction,
// measured clockwise in image coordinates. False when no sample fits in the image.
bool dominant_direction(const IntegralImage& integral, const cv::KeyPoint& keypoint, float scale,
                        float& degrees) {
  const int side = 2 * cvRound(2 * scale);
  const int half = side / 2;
  // Both halves of each wavelet have the same area.
  const float weight = 1.0f / static_cast<float>(half * side);
  const float corner = static_cast<float>(side - 1) / 2;
  std::array<float, 360> sum_x{}, sum_y{};
  bool any = false;
  for (const OrientationSample& sample : orientation_samples()) {
    const int x = cvRound(keypoint.pt.x + sample.x * scale - corner);
    const int y = cvRound(keypoint.pt.y + sample.y * scale - corner);
    if (y < 0 || y >= integral.height() + 1 - side || x < 0 || x >= integral.width() + 1 - side)
      continue;
    const std::uint32_t* top = integral.row(y) + x;
    const std::uint32_t* middle = integral.row(y + half) + x;
    const std::uint32_t* bottom = integral.row(y + side) + x;
    const auto left = static_cast<std::int32_t>(bottom[half] - top[half] - bottom[0] + top[0]);
    const auto right =
        static_cast<std::int32_t>(bottom[side] - top[side] - bottom[half] + top[half]);
    const auto upper = static_cast<std::int32_t>(middle[side] - top[side] - middle[0] + top[0]);
    const auto lower =
        static_cast<std::int32_t>(bottom[side] - middle[side] - bottom[0] + middle[0]);
    // OpenCV's y wavelet is upper minus lower; the direction below negates it back.
    const float dx = static_cast<float>(right - left) * weight * sample.weight;
    const float dy = static_cast<float>(upper - lower) * weight * sample.weight;
    const int bin = cvRound(cv::fastAtan2(dy, dx)) % 360;
    sum_x[bin] += dx;
    sum_y[bin] += dy;
    any = true;
  }
  if (!any) return false;
  // Window at i holds the bins within 29 degrees of i, over the circle: sums of a prefix over
  // three turns.
  std::array<double, 3 * 360 + 1> prefix_x{}, prefix_y{};
  for (int k = 0; k < 3 * 360; ++k) {
    prefix_x[k + 1] = prefix_x[k] + sum_x[k % 360];
    prefix_y[k + 1] = prefix_y[k] + sum_y[k % 360];
  }
  float best_x = 0.0f, best_y = 0.0f, best = 0.0f;
  for (int i = 0; i < 360; i += 5) {
    const int from = 360 + i - 29, to = 360 + i + 30;
    const auto x = static_cast<float>(prefix_x[to] - prefix_x[from]);
    const auto y = static_cast<float>(prefix_y[to] - prefix_y[from]);
    const float length = x * x + y * y;
    if (length > best) {
      best = length;
      best_x = x;
      best_y = y;
    }
  }
  degrees = cv::fastAtan2(-best_y, best_x);
  return true;
}

constexpr int kPatch = 20;
// Windows of at least this many pixels per patch pixel are sampled on a pyramid level unless the
// options ask for exact windows (their cost grows with the square of the keypoint's size):
// from 63 pixels for rotated windows, interpolated pixel by pixel, from 84 for upright ones,
// which are copied.
constexpr int kExactRotatedWindow = 3;
constexpr int kExactUprightWindow = 4;

// Weights of the 20 x 20 gradient samples: a Gaussian of sigma 3.3 samples.
const std::array<float, kPatch * kPatch>& descriptor_weights() {
  static const auto weights = [] {
    const cv::Mat g = cv::getGaussianKernel(kPatch, 3.3, CV_32F);
    std::array<float, kPatch * kPatch> table{};
    for (int i = 0; i < kPatch; ++i)
      for (int j = 0; j < kPatch; ++j) table[i * kPatch + j] = g.at<float>(i) * g.at<float>(j);
    return table;
  }();
  return weights;
}

// OpenCV's pixel-area weights (INTER_AREA) for shrinking `source` samples to `target`: each
// target sample averages the source samples its cell [d * scale, (d + 1) * scale) covers, with
// the fractions of samples at the cell's ends counted in proportion (and dropped below 1/1000).
// Here as, per target, one weight for the whole samples [first, last) and one for each end.
void area_cells(int source, int target, std::vector<AreaCell>& cells) {
  cells.resize(target);
  const double scale = static_cast<double>(source) / target;
  for (int d = 0; d < target; ++d) {
    AreaCell& cell = cells[d];
    const double begin = d * scale, end = begin + scale;
    const double width = std::min(scale, source - begin);
    cell.last = std::min(cvFloor(end), source - 1);
    cell.first = std::min(cvCeil(begin), cell.last);
    cell.whole = static_cast<float>(1.0 / width);
    cell.before = cell.first - begin > 1e-3 ? static_cast<float>((cell.first - begin) / width) : 0.0f;
    cell.after = end - cell.last > 1e-3
                     ? static_cast<float>(std::min(std::min(end - cell.last, 1.0), width) / width)
                     : 0.0f;
  }
}

// Rows of the keypoint's (20 + 1)s window in its frame, as OpenCV samples it (`side` bytes each).
// Oriented: rotated by the keypoint's angle with bilinear interpolation, rounded, and the nearest
// pixel (clamped) where the 2x2 neighbourhood leaves the image. Upright SURF's frame is the image
// at 270 degrees (window rows are image columns read upwards); its window is produced transposed,
// as image rows from the bottom up, read left to right, because area averaging does not depend
// on the order of the axes and image rows are contiguous.
class WindowSampler {
 public:
  WindowSampler(const cv::Mat& image, const cv::KeyPoint& keypoint, int side, bool upright)
      : image_(image), upright_(upright), side_(side) {
    const float offset = -static_cast<float>(side - 1) / 2;
    if (upright) {
      left_ = cvRound(keypoint.pt.x + offset);
      bottom_ = cvRound(keypoint.pt.y - offset);
      return;
    }
    const float radians = keypoint.angle * static_cast<float>(CV_PI / 180);
    sin_ = -std::sin(radians);
    cos_ = std::cos(radians);
    // Row starts accumulate in float, as OpenCV's do.
    start_x_ = keypoint.pt.x + offset * cos_ + offset * sin_;
    start_y_ = keypoint.pt.y - offset * sin_ + offset * cos_;
  }

  bool transposed() const { return upright_; }

  // Rows come in order 0, 1, 2, ...
  void next_row(unsigned char* out) {
    const int last_col = image_.cols - 1, last_row = image_.rows - 1;
    if (upright_) {
      const unsigned char* row = image_.ptr<unsigned char>(std::clamp(bottom_ - row_++, 0, last_row));
      if (left_ >= 0 && left_ + side_ <= image_.cols) {
        std::copy(row + left_, row + left_ + side_, out);
      } else {
        for (int j = 0; j < side_; ++j) out[j] = row[std::clamp(left_ + j, 0, last_col)];
      }
      return;
    }
    const double x0 = start_x_, y0 = start_y_;
    const double dx = cos_, dy = -static_cast<double>(sin_);
    auto inside = [&](int j) {
      const double x = x0 + j * dx, y = y0 + j * dy;
      return x >= 0.0 && y >= 0.0 && x < last_col && y < last_row;
    };
    // The samples whose 2x2 neighbourhood lies in the image are one run [first, end) of the row
    // (a line crosses a rectangle once), interpolated without per-sample checks.
    int first = 0, end = side_;
    narrow(x0, dx, last_col, first, end);
    narrow(y0, dy, last_row, first, end);
    while (first < end && !inside(first)) ++first;
    while (end > first && !inside(end - 1)) --end;
    while (first > 0 && inside(first - 1)) --first;
    while (end < side_ && inside(end)) ++end;
    for (int j = 0; j < side_; ++j) {
      if (j == first && first < end) {
        interpolate(x0, dx, y0, dy, first, end, out);
        j = end - 1;
        continue;
      }
      out[j] = image_.at<unsigned char>(std::clamp(cvRound(y0 + j * dy), 0, last_row),
                                        std::clamp(cvRound(x0 + j * dx), 0, last_col));
    }
    start_x_ += sin_;
    start_y_ += cos_;
  }

 private:
  // Narrows [first, end) to about the j with 0 <= origin + j * step < limit.
  static void narrow(double origin, double step, int limit, int& first, int& end) {
    if (step == 0.0) {
      if (!(origin >= 0.0 && origin < limit)) end = first;
      return;
    }
    double low = -origin / step, high = (limit - origin) / step;
    if (step < 0.0) std::swap(low, high);
    first = std::max(first, static_cast<int>(std::clamp(std::floor(low), -1.0, 1e9)));
    end = std::min(end, static_cast<int>(std::clamp(std::ceil(high) + 1.0, -1.0, 1e9)));
    end = std::max(end, first);
  }

  // Bilinear samples first .. end - 1 of the row, all of whose neighbourhoods are in the image.
  void interpolate(double x0, double dx, double y0, double dy, int first, int end,
                   unsigned char* out) const {
    const std::size_t stride = image_.step;
    const unsigned char* data = image_.data;
    for (int j = first; j < end; ++j) {
      const double x = x0 + j * dx, y = y0 + j * dy;
      // Non-negative here, so truncation is the floor.
      const int ix = static_cast<int>(x), iy = static_cast<int>(y);
      const float a = static_cast<float>(x - ix), b = static_cast<float>(y - iy);
      const unsigned char* p = data + iy * stride + ix;
      out[j] = static_cast<unsigned char>(cvRound(p[0] * (1.f - a) * (1.f - b) +
                                                  p[1] * a * (1.f - b) +
                                                  p[stride] * (1.f - a) * b +
                                                  p[stride + 1] * a * b));
    }
  }

  const cv::Mat& image_;
  bool upright_;
  int side_;
  int left_ = 0, bottom_ = 0, row_ = 0;
  float sin_ = 0, cos_ = 0, start_x_ = 0, start_y_ = 0;
};

}  // namespace

// The (20 + 1) x (20 + 1) patch of the keypoint: its window area-averaged to one pixel per scale
// unit with OpenCV's INTER_AREA weights and rounding to 8 bits, one window row at a time so that
// the window itself is never stored. Sums of whole samples are taken in integers from a running
// sum of the row; they differ from OpenCV's float sums by rounding alone.
void Extractor::sample_patch(const cv::KeyPoint& keypoint, PatchWorkspace& work) const {
  constexpr int n = kPatch + 1;
  const int side = static_cast<int>(n * keypoint_scale(keypoint));
  const int exact_limit = (options_.upright ? kExactUprightWindow : kExactRotatedWindow) * n;
  if (!options_.exact_windows && side >= exact_limit) {
    sample_patch_from_pyramid(keypoint, side, work);
    return;
  }
  WindowSampler sampler(image_, keypoint, side, options_.upright);
  if (side < n) {
    // Only keypoints of other detectors are this small; OpenCV enlarges their window.
    const int rows = std::max(side, 1);
    work.window.create(rows, rows, CV_8U);
    for (int i = 0; i < side; ++i) sampler.next_row(work.window.ptr<unsigned char>(i));
    if (sampler.transposed()) cv::transpose(work.window.clone(), work.window);
    cv::resize(work.window, work.patch, cv::Size(n, n), 0, 0, cv::INTER_AREA);
    return;
  }
  work.row.resize(side);
  work.running.resize(side + 1);
  std::array<float, n * n> sums{};
  const int factor = side / n;
  const bool whole = factor * n == side;
  if (!whole) area_cells(side, n, work.cells);
  std::array<float, n> across{};
  std::array<int, n * n> whole_sums{};
  for (int i = 0; i < side; ++i) {
    sampler.next_row(work.row.data());
    int total = 0;
    work.running[0] = 0;
    for (int j = 0; j < side; ++j) work.running[j + 1] = total += work.row[j];
    if (whole) {
      // Whole samples per cell: OpenCV's integer path.
      int* cell = whole_sums.data() + (i / factor) * n;
      for (int d = 0; d < n; ++d) cell[d] += work.running[(d + 1) * factor] - work.running[d * factor];
      continue;
    }
    for (int d = 0; d < n; ++d) {
      const AreaCell& c = work.cells[d];
      float value = static_cast<float>(work.running[c.last] - work.running[c.first]) * c.whole;
      if (c.before > 0.0f) value += work.row[c.first - 1] * c.before;
      if (c.after > 0.0f) value += work.row[c.last] * c.after;
      across[d] = value;
    }
    // Row i counts in the cell that ends after it wholly or in part, and in the next cell in part.
    for (int d = std::max(0, i * n / side - 1); d < n && work.cells[d].first - 1 <= i; ++d) {
      const AreaCell& c = work.cells[d];
      const float weight = i >= c.first && i < c.last ? c.whole
                           : i == c.first - 1         ? c.before
                           : i == c.last              ? c.after
                                                      : 0.0f;
      if (weight == 0.0f) continue;
      float* cell = sums.data() + d * n;
      for (int j = 0; j < n; ++j) cell[j] += weight * across[j];
    }
  }
  work.patch.create(n, n, CV_8U);
  const float inverse = 1.0f / static_cast<float>(factor * factor);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      // The upright window came transposed.
      const int k = sampler.transposed() ? c * n + r : r * n + c;
      // OpenCV rounds ties up for factor 2 and to even otherwise.
      work.patch.at<unsigned char>(r, c) =
          !whole        ? cv::saturate_cast<unsigned char>(sums[k])
          : factor == 2 ? static_cast<unsigned char>((whole_sums[k] + 2) >> 2)
                        : cv::saturate_cast<unsigned char>(whole_sums[k] * inverse);
    }
}

namespace {

// The descriptor: gradients of the patch (2 x 2 pixel differences, i.e. Haar wavelets of side 2s)
// weighted with a Gaussian, summed over 4 x 4 subregions of 5 x 5 samples as (sum dx, sum dy,
// sum |dx|, sum |dy|); the extended descriptor splits the sums of dx and |dx| by the sign of dy
// and those of dy and |dy| by the sign of dx.
void describe_patch(const cv::Mat& patch, bool extended, float* out) {
  std::array<float, kPatch * kPatch> gx{}, gy{};
  const auto& weights = descriptor_weights();
  for (int i = 0; i < kPatch; ++i) {
    const unsigned char* row = patch.ptr<unsigned char>(i);
    const unsigned char* next = patch.ptr<unsigned char>(i + 1);
    for (int j = 0; j < kPatch; ++j) {
      const float w = weights[i * kPatch + j];
      gx[i * kPatch + j] = static_cast<float>(row[j + 1] - row[j] + next[j + 1] - next[j]) * w;
      gy[i * kPatch + j] = static_cast<float>(next[j] - row[j] + next[j + 1] - row[j + 1]) * w;
    }
  }
  const int length = descriptor_length(extended);
  std::fill(out, out + length, 0.0f);
  const int per_cell = extended ? 8 : 4;
  for (int i = 0; i < kPatch; ++i) {
    for (int j = 0; j < kPatch; ++j) {
      const float dx = gx[i * kPatch + j], dy = gy[i * kPatch + j];
      float* bin = out + ((i / 5) * 4 + j / 5) * per_cell;
      if (!extended) {
        bin[0] += dx;
        bin[1] += dy;
        bin[2] += std::abs(dx);
        bin[3] += std::abs(dy);
      } else {
        float* by_dy = bin + (dy >= 0.0f ? 0 : 2);
        by_dy[0] += dx;
        by_dy[1] += std::abs(dx);
        float* by_dx = bin + (dx >= 0.0f ? 4 : 6);
        by_dx[0] += dy;
        by_dx[1] += std::abs(dy);
      }
    }
  }
  double norm = 0.0;
  for (int k = 0; k < length; ++k) norm += double(out[k]) * out[k];
  const auto scale = static_cast<float>(1.0 / (std::sqrt(norm) + FLT_EPSILON));
  for (int k = 0; k < length; ++k) out[k] *= scale;
}

}  // namespace

void IntegralImage::assign(const cv::Mat& gray8) {
  CV_Assert(gray8.empty() || gray8.type() == CV_8UC1);
  width_ = gray8.cols;
  height_ = gray8.rows;
  stride_ = gray8.cols + 1;
  data_.resize(static_cast<std::size_t>(height_ + 1) * stride_);
  std::fill(data_.begin(), data_.begin() + stride_, 0u);
  for (int y = 0; y < height_; ++y) {
    const std::uint8_t* source = gray8.ptr<std::uint8_t>(y);
    const std::uint32_t* above = data_.data() + y * stride_;
    std::uint32_t* entry = data_.data() + (y + 1) * stride_;
    std::uint32_t running = 0;
    entry[0] = 0;
    for (int x = 0; x < width_; ++x) {
      running += source[x];
      entry[x + 1] = above[x + 1] + running;
    }
  }
}

// Each patch pixel as the mean of 2 x 2 bilinear samples, at the centres of the quarters of its
// cell, of the pyramid level whose pixels are at most half the cell's side: an approximation of
// the mean of the cell's (cell side)^2 window samples at a cost independent of the scale.
void Extractor::sample_patch_from_pyramid(const cv::KeyPoint& keypoint, int side,
                                          PatchWorkspace& work) const {
  constexpr int n = kPatch + 1;
  const double cell = static_cast<double>(side) / n;
  int level = 0;
  while (level + 1 < static_cast<int>(pyramid_.size()) && (2 << level) <= cell / 2) ++level;
  const cv::Mat& image = pyramid_[level];
  const double unit = 1 << level;
  // Window sample (i, j) lies at origin + i * down + j * across in the image; a point t of the
  // cells' coordinates lies at sample t - 1/2.
  double origin_x, origin_y, down_x, down_y, across_x, across_y;
  const float offset = -static_cast<float>(side - 1) / 2;
  if (options_.upright) {
    origin_x = cvRound(keypoint.pt.x + offset);
    origin_y = cvRound(keypoint.pt.y - offset);
    down_x = 1, down_y = 0, across_x = 0, across_y = -1;
  } else {
    const float radians = keypoint.angle * static_cast<float>(CV_PI / 180);
    const float sin_dir = -std::sin(radians), cos_dir = std::cos(radians);
    origin_x = keypoint.pt.x + offset * cos_dir + offset * sin_dir;
    origin_y = keypoint.pt.y - offset * sin_dir + offset * cos_dir;
    down_x = sin_dir, down_y = cos_dir, across_x = cos_dir, across_y = -sin_dir;
  }
  // Sample (r, c) of the 2n x 2n grid of quarter-cell centres lies at window sample
  // (r + 1/2) * cell / 2 - 1/2 down and likewise across, and level pixel u covers image pixels
  // [unit * u, unit * (u + 1)): level coordinates are linear in r and c.
  const double centre = (unit - 1) / 2, half_cell = cell / 2;
  const double start = 0.5 * half_cell - 0.5;
  const double u0 = (origin_x + start * (down_x + across_x) - centre) / unit;
  const double v0 = (origin_y + start * (down_y + across_y) - centre) / unit;
  const double u_r = half_cell * down_x / unit, u_c = half_cell * across_x / unit;
  const double v_r = half_cell * down_y / unit, v_c = half_cell * across_y / unit;
  const int last_col = image.cols - 1, last_row = image.rows - 1;
  const int grid = 2 * n - 1;
  bool inside = last_col > 0 && last_row > 0;
  for (int corner = 0; corner < 4 && inside; ++corner) {
    const double u = u0 + (corner & 1) * grid * u_r + (corner >> 1) * grid * u_c;
    const double v = v0 + (corner & 1) * grid * v_r + (corner >> 1) * grid * v_c;
    inside = u >= 0.0 && v >= 0.0 && u < last_col && v < last_row;
  }
  const std::size_t stride = image.step;
  std::array<float, 4 * n * n> samples{};
  for (int r = 0; r <= grid; ++r) {
    float* out = samples.data() + r * 2 * n;
    for (int c = 0; c <= grid; ++c) {
      double u = u0 + r * u_r + c * u_c, v = v0 + r * v_r + c * v_c;
      if (!inside) {
        u = std::clamp(u, 0.0, std::max(last_col - 1e-9, 0.0));
        v = std::clamp(v, 0.0, std::max(last_row - 1e-9, 0.0));
      }
      const int iu = static_cast<int>(u), iv = static_cast<int>(v);
      const float a = static_cast<float>(u - iu), b = static_cast<float>(v - iv);
      const unsigned char* p = image.data + iv * stride + iu;
      const std::size_t right = iu < last_col ? 1 : 0, below = iv < last_row ? stride : 0;
      out[c] = p[0] * (1.f - a) * (1.f - b) + p[right] * a * (1.f - b) +
               p[below] * (1.f - a) * b + p[below + right] * a * b;
    }
  }
  work.patch.create(n, n, CV_8U);
  for (int p = 0; p < n; ++p) {
    const float* top = samples.data() + 2 * p * 2 * n;
    const float* bottom = top + 2 * n;
    unsigned char* row = work.patch.ptr<unsigned char>(p);
    for (int q = 0; q < n; ++q)
      row[q] = cv::saturate_cast<unsigned char>(
          (top[2 * q] + top[2 * q + 1] + bottom[2 * q] + bottom[2 * q + 1]) / 4);
  }
}

void Extractor::set_image(const cv::Mat& gray8) {
  image_ = gray8;
  integral_.assign(gray8);
  pyramid_.resize(1);
  pyramid_[0] = gray8;
  if (options_.exact_windows) return;
  // Levels of 2, 4 and 8 pixels for the windows of large keypoints.
  for (int level = 1; level <= 3; ++level) {
    const cv::Mat below = pyramid_[level - 1];  // a header: emplace_back may move the vector
    if (below.cols < 2 || below.rows < 2) break;
    pyramid_.emplace_back();
    cv::resize(below, pyramid_.back(), cv::Size(below.cols / 2, below.rows / 2), 0, 0,
               cv::INTER_AREA);
  }
}

void Extractor::detect(double threshold, std::vector<cv::KeyPoint>& keypoints) {
  keypoints.clear();
  const int height = integral_.height(), width = integral_.width();
  const int chunks = std::max(options_.threads, 1);
  found_.resize(chunks);
  const auto limit = static_cast<float>(threshold);
  for (int octave = 0; octave < options_.octaves; ++octave) {
    const int step = 1 << octave;
    std::vector<Layer> layers(options_.layers + 2);
    for (int l = 0; l < static_cast<int>(layers.size()); ++l) {
      layers[l].size = filter_size(octave, l);
      layers[l].margin = (layers[l].size / 2) / step;
      layers[l].filter = make_filter(layers[l].size, integral_.stride());
    }
    // OpenCV leaves octaves whose largest filter exceeds the image undefined; none follow.
    if (layers.back().size > height || layers.back().size > width) break;
    const int rows = height / step, cols = width / step;
    const std::size_t plane = static_cast<std::size_t>(rows) * cols;
    responses_.resize(plane * layers.size());

    run_chunks(chunks, rows, [&](int begin, int end, int) {
      for (int l = 0; l < static_cast<int>(layers.size()); ++l) {
        const Layer& layer = layers[l];
        const Span r = needed_span(height, layers, step, l), c = needed_span(width, layers, step, l);
        for (int i = std::max(begin, r.first); i < std::min(end, r.end); ++i) {
          const std::uint32_t* first =
              integral_.row(step * (i - layer.margin)) + step * (c.first - layer.margin);
          compute_response_row(first, step, c.end - c.first, layer.filter,
                               responses_.data() + plane * l + static_cast<std::size_t>(i) * cols +
                                   c.first);
        }
      }
    });

    for (auto& part : found_) part.clear();
    run_chunks(chunks, rows, [&](int begin, int end, int chunk) {
      for (int l = 1; l <= options_.layers; ++l) {
        const Layer& layer = layers[l];
        const int keep = (layers[l + 1].size / 2) / step + 1;
        const double size_step = layer.size - layers[l - 1].size;
        for (int i = std::max(begin, keep); i < std::min(end, rows - keep); ++i) {
          const float* here_row = responses_.data() + plane * l + static_cast<std::size_t>(i) * cols;
          for (int j = keep; j < cols - keep; ++j) {
            const float* here = here_row + j;
            if (!(*here > limit)) continue;
            const float* below = here - plane;
            const float* above = here + plane;
            std::array<double, 3> offset{};
            if (!is_local_maximum(below, here, above, cols) ||
                !refine_extremum(below, here, above, cols, offset))
              continue;
            const HessianParts parts = hessian_parts(
                integral_.row(step * (i - layer.margin)) + step * (j - layer.margin), layer.filter);
            const float trace = parts.dxx + parts.dyy;
            const int laplacian_sign = (trace > 0.0f) - (trace < 0.0f);
            const float centre = static_cast<float>(step - 1) * 0.5f;
            const auto x = static_cast<float>(step * j + centre + offset[0] * step);
            const auto y = static_cast<float>(step * i + centre + offset[1] * step);
            const auto size = static_cast<float>(cvRound(layer.size + offset[2] * size_step));
            found_[chunk].emplace_back(x, y, size, -1.0f, *here, octave, laplacian_sign);
          }
        }
      }
    });
    for (const auto& part : found_) keypoints.insert(keypoints.end(), part.begin(), part.end());
  }
  std::sort(keypoints.begin(), keypoints.end(), stronger);
}

void Extractor::orient(std::vector<cv::KeyPoint>& keypoints) {
  const int count = static_cast<int>(keypoints.size());
  keep_.assign(keypoints.size(), 0);
  run_chunks(options_.threads, count, [&](int begin, int end, int) {
    for (int k = begin; k < end; ++k) {
      cv::KeyPoint& keypoint = keypoints[k];
      const float scale = keypoint_scale(keypoint);
      const int side = 2 * cvRound(2 * scale);
      if (!(keypoint.size > 0.0f) || integral_.height() + 1 < side ||
          integral_.width() + 1 < side)
        continue;
      if (options_.upright) {
        keypoint.angle = 270.0f;
      } else if (!dominant_direction(integral_, keypoint, scale, keypoint.angle)) {
        continue;
      }
      keep_[k] = 1;
    }
  });
  std::size_t kept = 0;
  for (std::size_t k = 0; k < keypoints.size(); ++k)
    if (keep_[k]) keypoints[kept++] = keypoints[k];
  keypoints.resize(kept);
}

void Extractor::describe(const std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
  const int count = static_cast<int>(keypoints.size());
  descriptors.create(count, descriptor_length(options_.extended), CV_32F);
  const int chunks = std::max(options_.threads, 1);
  workspaces_.resize(chunks);
  run_chunks(chunks, count, [&](int begin, int end, int chunk) {
    for (int k = begin; k < end; ++k) {
      sample_patch(keypoints[k], workspaces_[chunk]);
      describe_patch(workspaces_[chunk].patch, options_.extended, descriptors.ptr<float>(k));
    }
  });
}

}  // namespace bearnav::surf
