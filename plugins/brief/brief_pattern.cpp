#include "brief_pattern.hpp"

#include <cstdlib>

#include "bearnav/random.hpp"

namespace bearnav::brief {
namespace {

using bearnav::SplitMix64;

// A normal deviate as the Irwin-Hall sum of 12 uniforms minus 6 (unit variance, CDF within
// 0.0025 of the normal's; its +-6 sigma bound is far beyond the patch edge at 2.5 sigma). Done in
// integers so that no floating-point library function can make two machines disagree: returns
// round(deviate * sigma) with sigma = numerator / denominator.
int rounded_normal(SplitMix64& random, std::int64_t sigma_numerator,
                   std::int64_t sigma_denominator) {
  std::int64_t sum = 0;
  // 32-bit uniforms keep the sum, scaled by sigma, well inside 64 bits
  for (int i = 0; i < 12; ++i) sum += static_cast<std::int64_t>(random.next() >> 32);
  const std::int64_t centred = sum - (std::int64_t{6} << 32);  // deviate * 2^32
  const std::int64_t scaled = centred * sigma_numerator;
  const std::int64_t unit = sigma_denominator << 32;
  const std::int64_t magnitude = (std::llabs(scaled) + unit / 2) / unit;
  return static_cast<int>(scaled < 0 ? -magnitude : magnitude);
}

cv::Point draw_point(SplitMix64& random, int patch_size, int radius) {
  // sigma = S / 5, i.e. variance S^2 / 25 as in the paper
  for (;;) {
    const int x = rounded_normal(random, patch_size, 5);
    const int y = rounded_normal(random, patch_size, 5);
    if (std::abs(x) <= radius && std::abs(y) <= radius) return {x, y};
  }
}

}  // namespace

int pattern_radius(int patch_size) { return (patch_size - 1) / 2; }

std::vector<IntensityTest> gaussian_test_pattern(int tests, int patch_size, std::uint64_t seed) {
  SplitMix64 random(seed);
  const int radius = pattern_radius(patch_size);
  std::vector<IntensityTest> pattern;
  pattern.reserve(tests);
  while (static_cast<int>(pattern.size()) < tests) {
    const cv::Point x = draw_point(random, patch_size, radius);
    const cv::Point y = draw_point(random, patch_size, radius);
    // a point compared with itself would be a bit that is always 0
    if (x != y) pattern.push_back({x, y});
  }
  return pattern;
}

}  // namespace bearnav::brief
