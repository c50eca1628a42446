#include "surf.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <thread>

namespace bearnav::surf {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Runs work(begin, end, worker) over `threads` contiguous chunks of [0, count), the first chunk on
// the calling thread. Contiguous chunks concatenated in order give the single-thread result.
template <class Work>
void parallel_for(int threads, int count, Work&& work) {
  threads = std::clamp(threads, 1, std::max(count, 1));
  auto bound = [&](int k) { return static_cast<int>(static_cast<long long>(count) * k / threads); };
  std::vector<std::thread> helpers;
  for (int k = 1; k < threads; ++k)
    helpers.emplace_back([&work, &bound, k] { work(bound(k), bound(k + 1), k); });
  work(0, bound(1), 0);
  for (auto& helper : helpers) helper.join();
}

// A box as the offsets of its four integral-image corners from the entry of the filter centre.
struct Box {
  std::ptrdiff_t top_left, top_right, bottom_left, bottom_right;
};

// Pixels [y0, y1) x [x0, x1) relative to the centre pixel.
Box make_box(std::ptrdiff_t stride, int y0, int x0, int y1, int x1) {
  return {y0 * stride + x0, y0 * stride + x1, y1 * stride + x0, y1 * stride + x1};
}

inline std::int32_t box_sum(const std::uint32_t* at, const Box& box) {
  return static_cast<std::int32_t>(at[box.bottom_right] - at[box.top_right] - at[box.bottom_left] +
                                   at[box.top_left]);
}

// The paper's box approximations of the second-order Gaussian derivatives for one filter side.
// A side 3 * lobe covers [-size/2, size - size/2) around the centre pixel: centred on the pixel
// for odd sides (first octave), half a pixel up-left of it for even ones (all later octaves,
// whose sides are doubled), so every filter of one octave shares one centre.
struct HessianFilter {
  Box xx_outer, xx_middle, yy_outer, yy_middle;
  Box xy_top_left, xy_bottom_right, xy_top_right, xy_bottom_left;
  float inverse_area;
};

HessianFilter make_filter(int size, std::ptrdiff_t stride) {
  const int lobe = size / 3;
  const int half = size / 2;
  const bool odd = size % 2 != 0;
  // The lobes of Dxx/Dyy are 2 * lobe - 1 wide (5 for the 9x9 filter); one more for even sides
  // keeps them symmetric about the half-pixel centre.
  const int width = odd ? 2 * lobe - 1 : 2 * lobe;
  const int across = (size - width) / 2 - half;
  // Dxy quadrants are separated by the centre row and column for odd sides, touch for even ones.
  const int gap = odd ? 1 : 0;
  HessianFilter f{};
  f.xx_outer = make_box(stride, across, -half, across + width, size - half);
  f.xx_middle = make_box(stride, across, lobe - half, across + width, 2 * lobe - half);
  f.yy_outer = make_box(stride, -half, across, size - half, across + width);
  f.yy_middle = make_box(stride, lobe - half, across, 2 * lobe - half, across + width);
  f.xy_top_left = make_box(stride, -lobe, -lobe, 0, 0);
  f.xy_bottom_right = make_box(stride, gap, gap, gap + lobe, gap + lobe);
  f.xy_top_right = make_box(stride, -lobe, gap, 0, gap + lobe);
  f.xy_bottom_left = make_box(stride, gap, -lobe, gap + lobe, 0);
  f.inverse_area = 1.0f / static_cast<float>(size * size);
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
  return {static_cast<float>(dxx) * f.inverse_area, static_cast<float>(dyy) * f.inverse_area,
          static_cast<float>(dxy) * f.inverse_area};
}

// 0.9 is the paper's relative weight of Dxy that balances the box approximation against the
// Gaussian derivatives it stands for.
inline float hessian_determinant(const HessianParts& p) {
  return p.dxx * p.dyy - 0.81f * p.dxy * p.dxy;
}

// Grid points of one octave where its largest filter fits in the image. Grid point (r, c) is
// pixel ((first_row + r) * step, (first_col + c) * step).
struct OctaveGrid {
  int octave = 0;
  int step = 1;
  int first_row = 0;
  int first_col = 0;
  int rows = 0;
  int cols = 0;
  float centre_offset = 0.0f;
};

// Range of grid indices i with i * step - half >= 0 and i * step - half + size <= extent.
bool fit_axis(int extent, int size, int step, int& first, int& count) {
  const int half = size / 2;
  if (extent < size) return false;
  first = (half + step - 1) / step;
  const int last = (extent - size + half) / step;
  count = last - first + 1;
  return count >= 3;  // the 3x3x3 neighbourhood needs a border cell on each side
}

bool make_grid(const IntegralImage& integral, int octave, int layers, OctaveGrid& grid) {
  grid.octave = octave;
  grid.step = 1 << octave;
  const int largest = filter_size(octave, layers + 1);
  grid.centre_offset = filter_size(octave, 0) % 2 != 0 ? 0.0f : -0.5f;
  return fit_axis(integral.height(), largest, grid.step, grid.first_row, grid.rows) &&
         fit_axis(integral.width(), largest, grid.step, grid.first_col, grid.cols);
}

const std::uint32_t* grid_entry(const IntegralImage& integral, const OctaveGrid& grid, int r,
                                int c) {
  return integral.row((grid.first_row + r) * grid.step) + (grid.first_col + c) * grid.step;
}

// The box-filter loop is most of SURF's time; on x86 it is also compiled for AVX2 (twice the lanes
// of the SSE2 baseline), chosen at load time by the CPU that runs it.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
void compute_response_rows(const IntegralImage& integral, const OctaveGrid& grid,
                           const HessianFilter& shared_filter, int row_begin, int row_end,
                           float* response) {
  // A local copy cannot alias the output, so the compiler keeps the offsets in registers and
  // vectorises the unit-step loop.
  const HessianFilter filter = shared_filter;
  const int cols = grid.cols;
  const int step = grid.step;
  for (int r = row_begin; r < row_end; ++r) {
    const std::uint32_t* at = grid_entry(integral, grid, r, 0);
    float* out = response + static_cast<std::ptrdiff_t>(r) * cols;
    if (step == 1) {
      for (int c = 0; c < cols; ++c) out[c] = hessian_determinant(hessian_parts(at + c, filter));
    } else {
      for (int c = 0; c < cols; ++c)
        out[c] = hessian_determinant(hessian_parts(at + c * step, filter));
    }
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
// extremum in grid units (x, y, layer); false when it lies outside the neighbourhood.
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
  return std::abs(offset[0]) < 1.0 && std::abs(offset[1]) < 1.0 && std::abs(offset[2]) < 1.0;
}

void detect_in_octave(const IntegralImage& integral, const Options& options, float threshold,
                      const OctaveGrid& grid, std::vector<cv::KeyPoint>& keypoints) {
  const int filter_count = options.layers + 2;
  const std::ptrdiff_t cols = grid.cols;
  const std::size_t plane = static_cast<std::size_t>(grid.rows) * grid.cols;
  std::vector<HessianFilter> filters;
  for (int layer = 0; layer < filter_count; ++layer)
    filters.push_back(make_filter(filter_size(grid.octave, layer), integral.stride()));

  // Every entry is written before it is read, so the planes are left uninitialised.
  const std::unique_ptr<float[]> responses(new float[plane * filter_count]);
  parallel_for(options.threads, grid.rows, [&](int begin, int end, int) {
    for (int layer = 0; layer < filter_count; ++layer)
      compute_response_rows(integral, grid, filters[layer], begin, end,
                            responses.get() + plane * layer);
  });

  const double size_step = filter_size(grid.octave, 1) - filter_size(grid.octave, 0);
  std::vector<std::vector<cv::KeyPoint>> found(std::max(options.threads, 1));
  parallel_for(options.threads, grid.rows - 2, [&](int begin, int end, int worker) {
    for (int r = begin + 1; r < end + 1; ++r) {
      for (int layer = 1; layer <= options.layers; ++layer) {
        const float* here_row = responses.get() + plane * layer + r * cols;
        for (int c = 1; c < grid.cols - 1; ++c) {
          const float* here = here_row + c;
          if (!(*here > threshold)) continue;
          const float* below = here - plane;
          const float* above = here + plane;
          std::array<double, 3> offset{};
          if (!is_local_maximum(below, here, above, cols) ||
              !refine_extremum(below, here, above, cols, offset))
            continue;
          const HessianParts parts =
              hessian_parts(grid_entry(integral, grid, r, c), filters[layer]);
          const float trace = parts.dxx + parts.dyy;
          const int laplacian_sign = (trace > 0.0f) - (trace < 0.0f);
          const double x = (grid.first_col + c + offset[0]) * grid.step + grid.centre_offset;
          const double y = (grid.first_row + r + offset[1]) * grid.step + grid.centre_offset;
          const double size = filter_size(grid.octave, layer) + offset[2] * size_step;
          found[worker].emplace_back(static_cast<float>(x), static_cast<float>(y),
                                     static_cast<float>(size), -1.0f, *here, grid.octave,
                                     laplacian_sign);
        }
      }
    }
  });
  for (const auto& part : found) keypoints.insert(keypoints.end(), part.begin(), part.end());
}

// Scale sigma of a keypoint: the 9x9 filter approximates a Gaussian of sigma 1.2.
inline double keypoint_sigma(const cv::KeyPoint& keypoint) { return 1.2 * keypoint.size / 9.0; }

// A Haar wavelet side rounded to an even number of pixels, so both halves are equal.
inline int haar_side(double width) {
  return std::max(2, 2 * static_cast<int>(std::lround(width / 2.0)));
}

// The integral-image corner whose Haar boxes are centred nearest to image point `coordinate`
// (pixel centres at integers): `base` is integral and `fraction` its exact remainder, so that a
// point moved by whole pixels samples exactly the same pattern moved by whole pixels.
inline int nearest_corner(int base, double fraction) {
  return base + static_cast<int>(std::floor(fraction + 1.0));
}

struct OrientationSample {
  int i, j;
  float weight;
};

// The paper's circular neighbourhood of radius 6 sigma, sampled every sigma, weighted with a
// Gaussian of 2 sigma.
const std::vector<OrientationSample>& orientation_samples() {
  static const std::vector<OrientationSample> samples = [] {
    std::vector<OrientationSample> list;
    for (int j = -6; j <= 6; ++j)
      for (int i = -6; i <= 6; ++i)
        if (i * i + j * j < 36)
          list.push_back({i, j, static_cast<float>(std::exp(-(i * i + j * j) / 8.0))});
    return list;
  }();
  return samples;
}

float dominant_orientation(const IntegralImage& integral, const cv::KeyPoint& keypoint) {
  const double sigma = keypoint_sigma(keypoint);
  const int side = haar_side(4.0 * sigma);
  const int base_x = static_cast<int>(std::floor(keypoint.pt.x));
  const int base_y = static_cast<int>(std::floor(keypoint.pt.y));
  const double fraction_x = keypoint.pt.x - base_x;
  const double fraction_y = keypoint.pt.y - base_y;

  struct Response {
    double angle, dx, dy;
  };
  const auto& samples = orientation_samples();
  std::vector<Response> responses;
  responses.reserve(samples.size() * 2);
  for (const auto& sample : samples) {
    float dx = 0.0f, dy = 0.0f;
    integral.haar(nearest_corner(base_y, fraction_y + sample.j * sigma),
                  nearest_corner(base_x, fraction_x + sample.i * sigma), side, dx, dy);
    if (dx == 0.0f && dy == 0.0f) continue;
    responses.push_back({std::atan2(dy, dx), double(dx) * sample.weight,
                         double(dy) * sample.weight});
  }
  if (responses.empty()) return 0.0f;
  std::sort(responses.begin(), responses.end(),
            [](const Response& a, const Response& b) { return a.angle < b.angle; });
  // Every window position that changes the set of responses starts at some response, so sliding
  // a 60-degree window from each response in turn (over the circle doubled) finds the best one.
  const std::size_t n = responses.size();
  for (std::size_t k = 0; k < n; ++k) {
    Response wrapped = responses[k];
    wrapped.angle += 2.0 * kPi;
    responses.push_back(wrapped);
  }
  const double window = kPi / 3.0;
  double sum_x = 0.0, sum_y = 0.0, best_norm = -1.0, best_x = 0.0, best_y = 0.0;
  std::size_t end = 0;
  for (std::size_t start = 0; start < n; ++start) {
    while (end < start + n && responses[end].angle < responses[start].angle + window) {
      sum_x += responses[end].dx;
      sum_y += responses[end].dy;
      ++end;
    }
    const double norm = sum_x * sum_x + sum_y * sum_y;
    if (norm > best_norm) {
      best_norm = norm;
      best_x = sum_x;
      best_y = sum_y;
    }
    sum_x -= responses[start].dx;
    sum_y -= responses[start].dy;
  }
  double degrees = std::atan2(best_y, best_x) * 180.0 / kPi;
  if (degrees < 0.0) degrees += 360.0;
  return degrees >= 360.0 ? 0.0f : static_cast<float>(degrees);
}

// 20 x 20 samples (4 x 4 subregions of 5 x 5), one sigma apart, weighted with a Gaussian of 3.3
// sigma centred on the keypoint.
constexpr int kDescriptorSamples = 20;
const std::array<float, kDescriptorSamples * kDescriptorSamples>& descriptor_weights() {
  static const auto weights = [] {
    std::array<float, kDescriptorSamples * kDescriptorSamples> table{};
    for (int v = 0; v < kDescriptorSamples; ++v)
      for (int u = 0; u < kDescriptorSamples; ++u) {
        const double du = u - 9.5, dv = v - 9.5;
        table[v * kDescriptorSamples + u] =
            static_cast<float>(std::exp(-(du * du + dv * dv) / (2.0 * 3.3 * 3.3)));
      }
    return table;
  }();
  return weights;
}

void describe_keypoint(const IntegralImage& integral, const cv::KeyPoint& keypoint, bool upright,
                       bool extended, float* out) {
  const double sigma = keypoint_sigma(keypoint);
  const int side = haar_side(2.0 * sigma);
  double cos_a = 1.0, sin_a = 0.0;
  if (!upright && keypoint.angle >= 0.0f) {
    const double radians = keypoint.angle * kPi / 180.0;
    cos_a = std::cos(radians);
    sin_a = std::sin(radians);
  }
  // Positions on a 1/64-pixel grid are exact binary fractions, so a keypoint moved by whole
  // pixels keeps exactly the same fractional part and samples exactly the same pattern.
  const double x = std::round(static_cast<double>(keypoint.pt.x) * 64.0) / 64.0;
  const double y = std::round(static_cast<double>(keypoint.pt.y) * 64.0) / 64.0;
  const int base_x = static_cast<int>(std::floor(x));
  const int base_y = static_cast<int>(std::floor(y));
  const double fraction_x = x - base_x;
  const double fraction_y = y - base_y;

  const int length = descriptor_length(extended);
  std::fill(out, out + length, 0.0f);
  const auto& weights = descriptor_weights();
  for (int v = 0; v < kDescriptorSamples; ++v) {
    const double sv = (v - 9.5) * sigma;
    for (int u = 0; u < kDescriptorSamples; ++u) {
      const double su = (u - 9.5) * sigma;
      float dx = 0.0f, dy = 0.0f;
      integral.haar(nearest_corner(base_y, fraction_y + su * sin_a + sv * cos_a),
                    nearest_corner(base_x, fraction_x + su * cos_a - sv * sin_a), side, dx, dy);
      const float weight = weights[v * kDescriptorSamples + u];
      // Responses in the keypoint's frame, so that the descriptor turns with the keypoint.
      const float du = weight * static_cast<float>(dx * cos_a + dy * sin_a);
      const float dv = weight * static_cast<float>(-dx * sin_a + dy * cos_a);
      const int cell = (v / 5) * 4 + u / 5;
      if (!extended) {
        float* bin = out + cell * 4;
        bin[0] += du;
        bin[1] += dv;
        bin[2] += std::abs(du);
        bin[3] += std::abs(dv);
      } else {
        // The extended descriptor splits each sum by the sign of the other response.
        float* bin = out + cell * 8;
        const int by_dv = dv < 0.0f ? 0 : 2;
        bin[by_dv] += du;
        bin[by_dv + 1] += std::abs(du);
        const int by_du = du < 0.0f ? 4 : 6;
        bin[by_du] += dv;
        bin[by_du + 1] += std::abs(dv);
      }
    }
  }
  double norm = 0.0;
  for (int k = 0; k < length; ++k) norm += double(out[k]) * out[k];
  if (norm > 0.0) {
    const float scale = static_cast<float>(1.0 / std::sqrt(norm));
    for (int k = 0; k < length; ++k) out[k] *= scale;
  }
}

}  // namespace

IntegralImage::IntegralImage(const cv::Mat& gray8)
    : width_(gray8.cols),
      height_(gray8.rows),
      stride_(gray8.cols + 1),
      data_(static_cast<std::size_t>(gray8.rows + 1) * (gray8.cols + 1), 0u) {
  CV_Assert(gray8.empty() || gray8.type() == CV_8UC1);
  for (int y = 0; y < height_; ++y) {
    const std::uint8_t* source = gray8.ptr<std::uint8_t>(y);
    const std::uint32_t* above = data_.data() + y * stride_;
    std::uint32_t* entry = data_.data() + (y + 1) * stride_;
    std::uint32_t running = 0;
    for (int x = 0; x < width_; ++x) {
      running += source[x];
      entry[x + 1] = above[x + 1] + running;
    }
  }
}

void IntegralImage::haar(int y, int x, int size, float& dx, float& dy) const {
  const int half = size / 2;
  const int x0 = std::clamp(x - half, 0, width_), x1 = std::clamp(x, 0, width_),
            x2 = std::clamp(x + half, 0, width_);
  const std::uint32_t* r0 = row(std::clamp(y - half, 0, height_));
  const std::uint32_t* r1 = row(std::clamp(y, 0, height_));
  const std::uint32_t* r2 = row(std::clamp(y + half, 0, height_));
  auto box = [](const std::uint32_t* top, const std::uint32_t* bottom, int left, int right) {
    return static_cast<std::int32_t>(bottom[right] - top[right] - bottom[left] + top[left]);
  };
  dx = static_cast<float>(box(r0, r2, x1, x2) - box(r0, r2, x0, x1));
  dy = static_cast<float>(box(r1, r2, x0, x2) - box(r0, r1, x0, x2));
}

int filter_size(int octave, int layer) { return (9 + 6 * layer) << octave; }

std::vector<cv::KeyPoint> detect(const IntegralImage& integral, const Options& options,
                                 double threshold) {
  std::vector<cv::KeyPoint> keypoints;
  for (int octave = 0; octave < options.octaves; ++octave) {
    OctaveGrid grid;
    if (!make_grid(integral, octave, options.layers, grid)) break;
    detect_in_octave(integral, options, static_cast<float>(threshold), grid, keypoints);
  }
  return keypoints;
}

void assign_orientations(const IntegralImage& integral, std::vector<cv::KeyPoint>& keypoints,
                         int threads) {
  parallel_for(threads, static_cast<int>(keypoints.size()), [&](int begin, int end, int) {
    for (int k = begin; k < end; ++k)
      if (keypoints[k].angle < 0.0f) keypoints[k].angle = dominant_orientation(integral, keypoints[k]);
  });
}

cv::Mat describe(const IntegralImage& integral, const std::vector<cv::KeyPoint>& keypoints,
                 bool upright, bool extended, int threads) {
  cv::Mat descriptors(static_cast<int>(keypoints.size()), descriptor_length(extended), CV_32F);
  parallel_for(threads, descriptors.rows, [&](int begin, int end, int) {
    for (int k = begin; k < end; ++k)
      describe_keypoint(integral, keypoints[k], upright, extended, descriptors.ptr<float>(k));
  });
  return descriptors;
}

}  // namespace bearnav::surf
