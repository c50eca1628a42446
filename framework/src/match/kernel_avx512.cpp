// AVX-512 with VPOPCNTDQ: 16 descriptors at a time, one popcount (or one fused multiply-add of a
// float) per 32-bit word. Built with
// -mavx512f -mavx512vpopcntdq; called only when the CPU has both.
#include "binary_index.hpp"
#if defined(__x86_64__)
// GCC 12's own AVX-512 headers trip -Wmaybe-uninitialized (their "undefined" pass-through operand).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include "kernel_simd.hpp"

namespace bearnav::matching {
namespace {

struct Avx512 {
  using V = __m512i;
  static constexpr int kLanes = 16;
  static V ones() { return _mm512_set1_epi32(-1); }
  template <int kWords>
  static V distances(const uint32_t* block, const uint32_t* query, int words) {
    V sum = _mm512_setzero_si512();
    for (int w = 0; w < words; ++w)
      sum = _mm512_add_epi32(
          sum, _mm512_popcnt_epi32(_mm512_xor_si512(_mm512_loadu_si512(block + w * kLanes),
                                                    _mm512_set1_epi32(query[w]))));
    return sum;
  }
  static V key(V distance, int bits, const uint32_t* order) {
    return _mm512_or_si512(_mm512_sll_epi32(distance, _mm_cvtsi32_si128(bits)),
                           _mm512_loadu_si512(order));
  }
  static V outside(int first, int begin, int end) {
    const V position = _mm512_add_epi32(
        _mm512_set1_epi32(first),
        _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
    const __mmask16 in = _mm512_cmpge_epi32_mask(position, _mm512_set1_epi32(begin)) &
                         _mm512_cmplt_epi32_mask(position, _mm512_set1_epi32(end));
    return _mm512_maskz_mov_epi32(static_cast<__mmask16>(~in), ones());
  }
  static V bit_or(V a, V b) { return _mm512_or_si512(a, b); }
  static V min_u32(V a, V b) { return _mm512_min_epu32(a, b); }
  static V max_u32(V a, V b) { return _mm512_max_epu32(a, b); }
  static void store(uint32_t* p, V v) { _mm512_storeu_si512(p, v); }
  using F = __m512;
  static F fzero() { return _mm512_setzero_ps(); }
  static F fload(const uint32_t* p) { return _mm512_loadu_ps(p); }
  static F fbroadcast(uint32_t word) { return _mm512_set1_ps(as_float(word)); }
  static F fsub(F a, F b) { return _mm512_sub_ps(a, b); }
  static F fadd(F a, F b) { return _mm512_add_ps(a, b); }
  static F fmadd(F a, F b, F c) { return _mm512_fmadd_ps(a, b, c); }
  static void fstore(float* p, F f) { _mm512_storeu_ps(p, f); }
};

}  // namespace

void nearest_two_avx512(const uint32_t* query, const Train& train, int begin, int end,
                        uint32_t keys[2]) {
  nearest_two_blocks<Avx512>(query, train, begin, end, keys);
}

void squared_l2_avx512(const uint32_t* query, const Train& train, int begin, int end, float* out) {
  squared_l2_blocks<Avx512>(query, train, begin, end, out);
}

}  // namespace bearnav::matching
#endif
