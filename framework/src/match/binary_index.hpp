// The matcher's kernels: exact nearest neighbours of binary descriptors by Hamming distance, and
// squared L2 distances of float descriptors, without OpenCV, so that the same sources build for
// any target (the NEON path is checked under qemu from these files alone).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace bearnav::matching {

// The descriptors (their bytes as 32-bit words; float descriptors are words too) one query set is
// matched against, ordered by y when a vertical limit prunes the
// candidates (those within the limit of a query are then one contiguous range of positions) and
// interleaved `lanes` at a time: word w of position p is at data[((p / lanes) * words + w) * lanes
// + p % lanes], so lanes = 1 is one descriptor after another.
struct Train {
  int count = 0;
  int words = 0;  // 32-bit words per descriptor, zero padded to an even number
  int lanes = 1;
  int index_bits = 0;  // a candidate's key is distance << index_bits | original index
  std::vector<uint32_t> order;  // original index of each position; padded positions: all ones
  std::vector<float> y;         // y of each position, ascending when sorted
  std::vector<uint32_t> data;
};

// One kernel: keys[0] and keys[1] receive the two smallest keys among positions [begin, end) for
// `query` (train.words words); UINT32_MAX where there are fewer candidates. Since a key orders by
// distance, then by original index, equal distances go to the lower index whatever the order of
// the positions: cv::BFMatcher's rule.
using NearestTwoFn = void (*)(const uint32_t* query, const Train& train, int begin, int end,
                              uint32_t keys[2]);

// out[p - begin] receives the squared L2 distance of the float `query` to position p, for p in
// [begin, end), summed in the kernel's own order: good to a relative 8 (n + 4) 2^-24 for n values,
// so the matcher recomputes the few nearest exactly as OpenCV does.
using SquaredL2Fn = void (*)(const uint32_t* query, const Train& train, int begin, int end,
                             float* out);

struct Kernel {
  const char* name;
  int lanes;
  NearestTwoFn nearest_two;
  SquaredL2Fn squared_l2;  // null: float descriptors go to cv::BFMatcher, which is faster
};

inline constexpr uint32_t kNoKey = 0xFFFFFFFFu;
// Longer descriptors (none of the shipped ones: SURF's longest is 512 bytes) are matched by
// cv::BFMatcher.
inline constexpr int kMaxBytes = 512;

// Bits a key needs for distances of descriptors of `bytes` bytes; the rest holds the index.
int index_bits_for(int bytes);
// True when the kernels take `count` descriptors of `bytes` bytes: at most kMaxBytes, and few
// enough for the index part of a key with room for the kNoKey sentinel.
bool keys_fit(int count, int bytes);

// Copies `count` descriptors of `bytes` bytes, `stride` bytes apart, into the kernel's layout;
// `ys` (one per descriptor) sorts them when `sort_by_y`, and is kept for window().
Train make_train(const uint8_t* rows, int count, int bytes, size_t stride, const float* ys,
                       bool sort_by_y, int lanes);

// The positions [begin, end) of a train sorted by y whose vertical displacement from a point at
// `y` is within `limit`, measured as the voting does: |view y - map y| in float arithmetic.
// `train_is_map` says which side the train is.
void window(const Train& train, float y, double limit, bool train_is_map, int& begin,
            int& end);

// Two smallest of a kernel's per-lane bests and seconds.
void reduce_lanes(const uint32_t* firsts, const uint32_t* seconds, int lanes, uint32_t keys[2]);

// The kernels compiled into this build, fastest first, whether or not this CPU runs them.
const std::vector<Kernel>& compiled_kernels();
// Whether this CPU can run the named kernel.
bool cpu_supports(const Kernel& kernel);

// Each kernel's entry point; the ones for other targets are absent from the build.
void nearest_two_scalar(const uint32_t*, const Train&, int, int, uint32_t[2]);
void nearest_two_avx2(const uint32_t*, const Train&, int, int, uint32_t[2]);
void nearest_two_avx512(const uint32_t*, const Train&, int, int, uint32_t[2]);
void nearest_two_neon(const uint32_t*, const Train&, int, int, uint32_t[2]);
void squared_l2_avx2(const uint32_t*, const Train&, int, int, float*);
void squared_l2_avx512(const uint32_t*, const Train&, int, int, float*);
void squared_l2_neon(const uint32_t*, const Train&, int, int, float*);

}  // namespace bearnav::matching
