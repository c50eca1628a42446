// NEON: 4 descriptors at a time, bits counted per byte (vcnt), byte counts summed before they are
// widened. Every aarch64 CPU has it.
#include "binary_index.hpp"
#if defined(__aarch64__)
#include <arm_neon.h>

#include "kernel_simd.hpp"

namespace bearnav::matching {
namespace {

struct Neon {
  using V = uint32x4_t;
  static constexpr int kLanes = 4;
  static V ones() { return vdupq_n_u32(0xFFFFFFFFu); }
  template <int kWords>
  static V distances(const uint32_t* block, const uint32_t* query, int words) {
    V sum = vdupq_n_u32(0);
    // a byte counts at most 8 bits per word, so 31 words fit in it before it is widened
    for (int w0 = 0; w0 < words; w0 += 31) {
      uint8x16_t bytes = vdupq_n_u8(0);
      for (int w = w0, stop = w0 + 31 < words ? w0 + 31 : words; w < stop; ++w)
        bytes = vaddq_u8(bytes, vcntq_u8(vreinterpretq_u8_u32(
                                    veorq_u32(vld1q_u32(block + w * kLanes), vdupq_n_u32(query[w])))));
      sum = vaddq_u32(sum, vpaddlq_u16(vpaddlq_u8(bytes)));
    }
    return sum;
  }
  static V key(V distance, int bits, const uint32_t* order) {
    return vorrq_u32(vshlq_u32(distance, vdupq_n_s32(bits)), vld1q_u32(order));
  }
  static V outside(int first, int begin, int end) {
    static const int32_t lanes[4] = {0, 1, 2, 3};
    const int32x4_t position = vaddq_s32(vdupq_n_s32(first), vld1q_s32(lanes));
    return vorrq_u32(vcltq_s32(position, vdupq_n_s32(begin)), vcgeq_s32(position, vdupq_n_s32(end)));
  }
  static V bit_or(V a, V b) { return vorrq_u32(a, b); }
  static V min_u32(V a, V b) { return vminq_u32(a, b); }
  static V max_u32(V a, V b) { return vmaxq_u32(a, b); }
  static void store(uint32_t* p, V v) { vst1q_u32(p, v); }
  using F = float32x4_t;
  static F fzero() { return vdupq_n_f32(0.f); }
  static F fload(const uint32_t* p) { return vreinterpretq_f32_u32(vld1q_u32(p)); }
  static F fbroadcast(uint32_t word) { return vdupq_n_f32(as_float(word)); }
  static F fsub(F a, F b) { return vsubq_f32(a, b); }
  static F fadd(F a, F b) { return vaddq_f32(a, b); }
  static F fmadd(F a, F b, F c) { return vfmaq_f32(c, a, b); }
  static void fstore(float* p, F f) { vst1q_f32(p, f); }
};

}  // namespace

void nearest_two_neon(const uint32_t* query, const Train& train, int begin, int end,
                      uint32_t keys[2]) {
  nearest_two_blocks<Neon>(query, train, begin, end, keys);
}

void squared_l2_neon(const uint32_t* query, const Train& train, int begin, int end, float* out) {
  squared_l2_blocks<Neon>(query, train, begin, end, out);
}

}  // namespace bearnav::matching
#endif
