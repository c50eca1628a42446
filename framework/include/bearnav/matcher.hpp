#pragma once
// The code paths of the brute-force matcher. match_features (pipeline.hpp) picks the fastest one
// this CPU runs; every path gives the same matches as cv::BFMatcher.
#include <string>
#include <vector>

#include "bearnav/pipeline.hpp"

namespace bearnav {

// The paths this CPU runs, fastest first: "avx512" (AVX-512 with VPOPCNTDQ), "avx2" (with FMA),
// "scalar" (popcnt) on x86-64, "neon", "scalar" on aarch64; last "opencv" (cv::BFMatcher), which
// runs everywhere. Binary (Hamming) descriptors are matched by the path's kernel; float (L2) ones
// by the vector paths' kernels, except that the few candidates that can be nearest are measured
// again with OpenCV's own distance function (on "scalar" they go to cv::BFMatcher, whose SSE2 code
// is faster). Descriptors over 512 bytes go to cv::BFMatcher on every path.
BEARNAV_API std::vector<std::string> match_paths();

// The path match_features uses: the environment variable BEARNAV_MATCH_PATH when set (one of
// match_paths(); otherwise Error), else the first of match_paths().
BEARNAV_API std::string default_match_path();

// match_features on a named path; Error when this CPU does not run it.
BEARNAV_API std::vector<Match> match_features_on(const std::string& path, const Features& map,
                                                 const Features& view,
                                                 const MatchingParams& params);

}  // namespace bearnav
