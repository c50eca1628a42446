#include "binary_index.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string_view>

namespace bearnav::matching {

int index_bits_for(int bytes) {
  int distance_bits = 0;
  while ((8u * static_cast<unsigned>(bytes)) >> distance_bits) ++distance_bits;
  return 32 - distance_bits;
}

bool keys_fit(int count, int bytes) {
  return bytes > 0 && bytes <= kMaxBytes &&
         static_cast<uint32_t>(count) < (1u << index_bits_for(bytes));
}

Train make_train(const uint8_t* rows, int count, int bytes, size_t stride, const float* ys,
                       bool sort_by_y, int lanes) {
  Train train;
  train.count = count;
  train.words = (bytes + 7) / 8 * 2;
  train.lanes = lanes;
  train.index_bits = index_bits_for(bytes);
  const int blocks = (count + lanes - 1) / lanes;
  const int padded = blocks * lanes;
  train.order.resize(padded, kNoKey);
  std::iota(train.order.begin(), train.order.begin() + count, 0u);
  if (sort_by_y)
    std::stable_sort(train.order.begin(), train.order.begin() + count,
                     [&](uint32_t a, uint32_t b) { return ys[a] < ys[b]; });
  train.y.resize(count);
  train.data.assign(static_cast<size_t>(padded) * train.words, 0u);
  uint32_t word[kMaxBytes / 4] = {};
  for (int p = 0; p < count; ++p) {
    const uint32_t i = train.order[p];
    train.y[p] = ys[i];
    std::memcpy(word, rows + i * stride, bytes);
    uint32_t* block = train.data.data() + static_cast<size_t>(p / lanes) * train.words * lanes;
    for (int w = 0; w < train.words; ++w) block[w * lanes + p % lanes] = word[w];
  }
  return train;
}

void window(const Train& train, float y, double limit, bool train_is_map, int& begin,
            int& end) {
  if (std::isinf(limit)) {
    begin = 0;
    end = train.count;
    return;
  }
  // view y - map y only falls as the map's y grows, and only grows with the view's, so either
  // way the candidates are one run of the sorted positions, found with the voting's arithmetic.
  auto displacement = [&](float other) { return train_is_map ? y - other : other - y; };
  const auto first = train.y.begin(), last = train.y.end();
  if (train_is_map) {
    begin = static_cast<int>(
        std::partition_point(first, last, [&](float m) { return displacement(m) > limit; }) -
        first);
    end = static_cast<int>(
        std::partition_point(first, last, [&](float m) { return displacement(m) >= -limit; }) -
        first);
  } else {
    begin = static_cast<int>(
        std::partition_point(first, last, [&](float v) { return displacement(v) < -limit; }) -
        first);
    end = static_cast<int>(
        std::partition_point(first, last, [&](float v) { return displacement(v) <= limit; }) -
        first);
  }
  end = std::max(begin, end);
}

void reduce_lanes(const uint32_t* firsts, const uint32_t* seconds, int lanes, uint32_t keys[2]) {
  keys[0] = keys[1] = kNoKey;
  auto offer = [&](uint32_t key) {
    if (key >= keys[1]) return;
    if (key < keys[0]) {
      keys[1] = keys[0];
      keys[0] = key;
    } else {
      keys[1] = key;
    }
  };
  for (int l = 0; l < lanes; ++l) {
    offer(firsts[l]);
    offer(seconds[l]);
  }
}

const std::vector<Kernel>& compiled_kernels() {
  static const std::vector<Kernel> kernels{
#if defined(__x86_64__)
      {"avx512", 16, &nearest_two_avx512, &squared_l2_avx512},
      {"avx2", 8, &nearest_two_avx2, &squared_l2_avx2},
#endif
#if defined(__aarch64__)
      {"neon", 4, &nearest_two_neon, &squared_l2_neon},
#endif
      {"scalar", 1, &nearest_two_scalar, nullptr},
  };
  return kernels;
}

bool cpu_supports(const Kernel& kernel) {
  const std::string_view name = kernel.name;
#if defined(__x86_64__)
  if (name == "avx512")
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vpopcntdq");
  if (name == "avx2") return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  // built for the popcnt instruction, which x86-64 CPUs before 2008 lack
  if (name == "scalar") return __builtin_cpu_supports("popcnt");
  return false;
#else
  return name == "scalar" || name == "neon";  // NEON is part of every aarch64 CPU
#endif
}

}  // namespace bearnav::matching
