// The matcher's kernels against its scalar kernel, from the matcher's own sources without OpenCV,
// so that it cross-compiles for aarch64 and runs under qemu-user (see neon_under_qemu.sh). Exits 1
// and names the first difference; on x86-64 it checks the AVX paths the CPU has the same way.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "binary_index.hpp"

using namespace bearnav::matching;

namespace {

uint64_t state = 0x2545F4914F6CDD1DULL;
uint64_t next_random() {  // splitmix64: the same numbers on every target
  uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

struct Set {
  std::vector<uint8_t> rows;
  std::vector<float> ys;
};

// `distinct` > 0: rows drawn from that many patterns, so that distances tie.
Set random_set(int count, int bytes, int distinct) {
  std::vector<uint8_t> palette(static_cast<size_t>(std::max(distinct, 1)) * bytes);
  for (auto& b : palette) b = static_cast<uint8_t>(next_random());
  Set set;
  set.rows.resize(static_cast<size_t>(count) * bytes);
  for (int i = 0; i < count; ++i) {
    uint8_t* row = set.rows.data() + static_cast<size_t>(i) * bytes;
    if (distinct > 0)
      std::memcpy(row, palette.data() + (next_random() % distinct) * bytes, bytes);
    else
      for (int b = 0; b < bytes; ++b) row[b] = static_cast<uint8_t>(next_random());
    set.ys.push_back(static_cast<float>(next_random() % 4800) / 10.f);
  }
  return set;
}

const Kernel* kernel_named(const char* name) {
  for (const auto& k : compiled_kernels())
    if (std::strcmp(k.name, name) == 0) return &k;
  return nullptr;
}

}  // namespace

int main() {
  const Kernel* scalar = kernel_named("scalar");
  long compared = 0;
  int kernels_checked = 0;
  for (const Kernel& kernel : compiled_kernels()) {
    if (&kernel == scalar || !cpu_supports(kernel)) continue;
    ++kernels_checked;
    for (int bytes : {32, 64, 16, 20, 3, 256})
      for (int distinct : {0, 3})
        for (auto [train_count, query_count] : {std::pair{1, 5}, {13, 40}, {517, 300}}) {
          const Set train_set = random_set(train_count, bytes, distinct);
          const Set query_set = random_set(query_count, bytes, distinct);
          for (double limit : {double(INFINITY), 40.0, 0.0})
            for (bool train_is_map : {true, false}) {
              const bool sorted = !std::isinf(limit);
              const Train reference = make_train(train_set.rows.data(), train_count, bytes,
                                                       bytes, train_set.ys.data(), sorted, 1);
              const Train laned = make_train(train_set.rows.data(), train_count, bytes, bytes,
                                                   train_set.ys.data(), sorted, kernel.lanes);
              const Train queries = make_train(query_set.rows.data(), query_count, bytes,
                                                     bytes, query_set.ys.data(), false, 1);
              for (int q = 0; q < query_count; ++q) {
                int begin, end;
                window(reference, query_set.ys[q], limit, train_is_map, begin, end);
                // the window holds exactly the positions within the limit, measured as voting does
                for (int p = 0; p < train_count; ++p) {
                  const float view_y = train_is_map ? query_set.ys[q] : reference.y[p];
                  const float map_y = train_is_map ? reference.y[p] : query_set.ys[q];
                  const bool inside = std::abs(view_y - map_y) <= limit;
                  if (inside != (p >= begin && p < end)) {
                    std::printf("FAIL window: query %d position %d\n", q, p);
                    return 1;
                  }
                }
                const uint32_t* query = queries.data.data() + static_cast<size_t>(q) * queries.words;
                uint32_t expected[2], got[2];
                scalar->nearest_two(query, reference, begin, end, expected);
                kernel.nearest_two(query, laned, begin, end, got);
                ++compared;
                if (expected[0] != got[0] || expected[1] != got[1]) {
                  std::printf("FAIL %s: %d bytes, %d vs %d, limit %g, query %d: keys %08x %08x, "
                              "scalar %08x %08x\n",
                              kernel.name, bytes, query_count, train_count, limit, q, got[0],
                              got[1], expected[0], expected[1]);
                  return 1;
                }
              }
            }
        }
    // float distances, in any order of summation, within the bound the matcher relies on of the
    // sum in double
    for (int dims : {64, 128, 7}) {
      const int count = 77;
      std::vector<float> values(static_cast<size_t>(count + 1) * dims);
      for (auto& v : values) v = static_cast<float>(next_random() % 2000001) / 1e6f - 1.f;
      std::vector<float> ys(count + 1, 0.f);
      const auto* bytes = reinterpret_cast<const uint8_t*>(values.data());
      const Train laned = make_train(bytes, count, dims * 4, dims * 4, ys.data(), false, kernel.lanes);
      const Train query = make_train(bytes + static_cast<size_t>(count) * dims * 4, 1, dims * 4,
                                     dims * 4, ys.data(), false, 1);
      for (auto [begin, end] : {std::pair{0, count}, {3, 41}, {17, 18}}) {
        std::vector<float> expected(end - begin), got(end - begin);
        for (int p = begin; p < end; ++p) {
          double sum = 0;
          for (int d = 0; d < dims; ++d) {
            const double t = values[static_cast<size_t>(p) * dims + d] -
                             values[static_cast<size_t>(count) * dims + d];
            sum += t * t;
          }
          expected[p - begin] = static_cast<float>(sum);
        }
        kernel.squared_l2(query.data.data(), laned, begin, end, got.data());
        for (int i = 0; i < end - begin; ++i)
          if (std::abs(got[i] - expected[i]) > 8.f * (dims + 4) * 0x1p-24f * expected[i]) {
            std::printf("FAIL %s: %d floats, position %d: %.9g, exact %.9g\n", kernel.name, dims,
                        begin + i, got[i], expected[i]);
            return 1;
          }
      }
    }
    std::printf("%s equals scalar (Hamming), is within the bound (L2)\n", kernel.name);
  }
  if (kernels_checked == 0) {
    std::printf("FAIL: no vector kernel runs here\n");
    return 1;
  }
  std::printf("%ld queries compared\n", compared);
  return 0;
}
