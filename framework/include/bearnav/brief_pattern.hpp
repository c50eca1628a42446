#pragma once
// The comparison pattern of a BRIEF descriptor and its file format. It lives in the framework
// because two parts that may not depend on each other share it: the `brief` plugin, which
// describes keypoints with a pattern, and `bearnav train-descriptor` (benchmarks/), which evolves
// patterns (GRIEF) and writes them.
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "bearnav/export.hpp"
#include "bearnav/random.hpp"

namespace bearnav::brief {

// One binary test of BRIEF: the bit is 1 iff the smoothed intensity at `x` is below the one at
// `y`. Offsets are relative to the keypoint, in pixels. Bit i of a descriptor is bit i % 8 of
// byte i / 8.
struct IntensityTest {
  cv::Point x;
  cv::Point y;
  bool operator==(const IntensityTest& other) const { return x == other.x && y == other.y; }
};

// The seed of the one pattern every bearnav BRIEF descriptor uses by default; changing it changes
// every descriptor ever stored in a map.
inline constexpr std::uint64_t kPatternSeed = 0x42524945463235ULL;  // "BRIEF25"

// Calonder et al. 2010, sampling strategy G II: both points of each test drawn independently
// from an isotropic Gaussian of variance S^2/25 around the keypoint, S = patch_size, redrawn
// when they fall outside the patch or when a test would compare a point with itself. The first
// n tests do not depend on how many are asked for, so BRIEF-128 is a prefix of BRIEF-256.
BEARNAV_API std::vector<IntensityTest> gaussian_test_pattern(int tests, int patch_size,
                                                             std::uint64_t seed = kPatternSeed);

// The next test gaussian_test_pattern would draw from `random`.
BEARNAV_API IntensityTest random_test(SplitMix64& random, int patch_size);

// Largest |offset| the pattern can contain for this patch size.
BEARNAV_API int pattern_radius(int patch_size);

// A pattern file: JSON {"name", "bytes", "pairs": [[x1, y1, x2, y2], ...], "trained_on", "seed",
// "generations"}, one pair per bit (bytes * 8 of them).
struct PatternFile {
  std::string name;
  int bytes = 32;
  std::vector<IntensityTest> pairs;
  std::vector<std::string> trained_on;  // dataset names
  std::uint64_t seed = 0;
  int generations = 0;
};

// Parses a pattern file's text; `origin` names it in errors. Throws Error "ORIGIN: /pointer:
// what was expected, got what" on anything else (not JSON, a missing field, a wrong number of
// pairs, a pair that is not four integers, an offset beyond `max_offset`, a point compared with
// itself).
BEARNAV_API PatternFile parse_pattern(const std::string& text, const std::string& origin,
                                      int max_offset);
BEARNAV_API PatternFile read_pattern_file(const std::filesystem::path& file, int max_offset);

// The file's JSON text (one pair per line), which parse_pattern reads back to the same pattern.
BEARNAV_API std::string pattern_json(const PatternFile& pattern);

// A fingerprint of what a pattern computes (its pairs, in order), as 16 hex digits (FNV-1a, 64
// bits): maps record it, so that a repeat with a different pattern file is refused. It tells
// mistakes apart, not forgeries.
BEARNAV_API std::string pattern_hash(const std::vector<IntensityTest>& pairs);

}  // namespace bearnav::brief
