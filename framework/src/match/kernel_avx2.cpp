// AVX2, which has no vector popcount: 8 descriptors at a time, bits counted per nibble by table
// lookup (Mula's method), byte counts summed before they are widened; floats by fused multiply-add.
// Built with -mavx2 -mfma; called only when the CPU has both.
#include "binary_index.hpp"
#if defined(__x86_64__)
#include <immintrin.h>

#include "kernel_simd.hpp"

namespace bearnav::matching {
namespace {

struct Avx2 {
  using V = __m256i;
  static constexpr int kLanes = 8;
  static V ones() { return _mm256_set1_epi32(-1); }
  template <int kWords>
  static V distances(const uint32_t* block, const uint32_t* query, int words) {
    const V table = _mm256_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4, 0, 1, 1, 2, 1,
                                     2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4);
    const V nibble = _mm256_set1_epi8(0x0F);
    V sum = _mm256_setzero_si256();
    // a byte counts at most 8 bits per word, so 31 words fit in it before it is widened
    for (int w0 = 0; w0 < words; w0 += 31) {
      V bytes = _mm256_setzero_si256();
      for (int w = w0, stop = w0 + 31 < words ? w0 + 31 : words; w < stop; ++w) {
        const V x = _mm256_xor_si256(
            _mm256_loadu_si256(reinterpret_cast<const __m256i*>(block + w * kLanes)),
            _mm256_set1_epi32(static_cast<int>(query[w])));
        const V low = _mm256_shuffle_epi8(table, _mm256_and_si256(x, nibble));
        const V high = _mm256_shuffle_epi8(table, _mm256_and_si256(_mm256_srli_epi16(x, 4), nibble));
        bytes = _mm256_add_epi8(bytes, _mm256_add_epi8(low, high));
      }
      sum = _mm256_add_epi32(sum, _mm256_madd_epi16(_mm256_maddubs_epi16(bytes, _mm256_set1_epi8(1)),
                                                    _mm256_set1_epi16(1)));
    }
    return sum;
  }
  static V key(V distance, int bits, const uint32_t* order) {
    return _mm256_or_si256(_mm256_sll_epi32(distance, _mm_cvtsi32_si128(bits)),
                           _mm256_loadu_si256(reinterpret_cast<const __m256i*>(order)));
  }
  static V outside(int first, int begin, int end) {
    const V position =
        _mm256_add_epi32(_mm256_set1_epi32(first), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    return _mm256_or_si256(_mm256_cmpgt_epi32(_mm256_set1_epi32(begin), position),
                           _mm256_cmpgt_epi32(position, _mm256_set1_epi32(end - 1)));
  }
  static V bit_or(V a, V b) { return _mm256_or_si256(a, b); }
  static V min_u32(V a, V b) { return _mm256_min_epu32(a, b); }
  static V max_u32(V a, V b) { return _mm256_max_epu32(a, b); }
  static void store(uint32_t* p, V v) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v); }
  using F = __m256;
  static F fzero() { return _mm256_setzero_ps(); }
  static F fload(const uint32_t* p) { return _mm256_loadu_ps(reinterpret_cast<const float*>(p)); }
  static F fbroadcast(uint32_t word) { return _mm256_set1_ps(as_float(word)); }
  static F fsub(F a, F b) { return _mm256_sub_ps(a, b); }
  static F fadd(F a, F b) { return _mm256_add_ps(a, b); }
  static F fmadd(F a, F b, F c) { return _mm256_fmadd_ps(a, b, c); }
  static void fstore(float* p, F f) { _mm256_storeu_ps(p, f); }
};

}  // namespace

void nearest_two_avx2(const uint32_t* query, const Train& train, int begin, int end,
                      uint32_t keys[2]) {
  nearest_two_blocks<Avx2>(query, train, begin, end, keys);
}

void squared_l2_avx2(const uint32_t* query, const Train& train, int begin, int end, float* out) {
  squared_l2_blocks<Avx2>(query, train, begin, end, out);
}

}  // namespace bearnav::matching
#endif
