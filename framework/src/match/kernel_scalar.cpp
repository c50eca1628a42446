// The reference kernel; on x86-64 built with -mpopcnt (see framework/CMakeLists.txt).
#include <cstring>

#include "binary_index.hpp"

namespace bearnav::matching {

namespace {

template <int kPairs>  // 64-bit words per descriptor; 0: train.words / 2
void scan_rows(const uint32_t* query, const Train& train, int begin, int end, uint32_t keys[2]) {
  const int pairs = kPairs ? kPairs : train.words / 2;
  uint64_t q[kMaxBytes / 8];
  std::memcpy(q, query, pairs * 8);
  uint32_t first = kNoKey, second = kNoKey;
  for (int p = begin; p < end; ++p) {
    const uint32_t* row = train.data.data() + static_cast<size_t>(p) * train.words;
    uint32_t distance = 0;
    for (int w = 0; w < pairs; ++w) {
      uint64_t r;
      std::memcpy(&r, row + 2 * w, 8);
      distance += __builtin_popcountll(q[w] ^ r);
    }
    const uint32_t key = distance << train.index_bits | train.order[p];
    if (key < second) {
      if (key < first) {
        second = first;
        first = key;
      } else {
        second = key;
      }
    }
  }
  keys[0] = first;
  keys[1] = second;
}

}  // namespace

// The common descriptor lengths (32 and 64 bytes) get loops the compiler unrolls.
void nearest_two_scalar(const uint32_t* query, const Train& train, int begin, int end,
                        uint32_t keys[2]) {
  switch (train.words) {
    case 8: return scan_rows<4>(query, train, begin, end, keys);
    case 16: return scan_rows<8>(query, train, begin, end, keys);
    default: return scan_rows<0>(query, train, begin, end, keys);
  }
}

}  // namespace bearnav::matching
