#pragma once
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace bearnav::brief {

// One binary test of BRIEF: the bit is 1 iff the smoothed intensity at `x` is below the one at
// `y`. Offsets are relative to the keypoint, in pixels.
struct IntensityTest {
  cv::Point x;
  cv::Point y;
};

// The seed of the one pattern every bearnav BRIEF descriptor uses; changing it changes every
// descriptor ever stored in a map.
inline constexpr std::uint64_t kPatternSeed = 0x42524945463235ULL;  // "BRIEF25"

// Calonder et al. 2010, sampling strategy G II: both points of each test drawn independently
// from an isotropic Gaussian of variance S^2/25 around the keypoint, S = patch_size, redrawn
// when they fall outside the patch or when a test would compare a point with itself. The first
// n tests do not depend on how many are asked for, so BRIEF-128 is a prefix of BRIEF-256.
std::vector<IntensityTest> gaussian_test_pattern(int tests, int patch_size,
                                                 std::uint64_t seed = kPatternSeed);

// Largest |offset| the pattern can contain for this patch size.
int pattern_radius(int patch_size);

}  // namespace bearnav::brief
