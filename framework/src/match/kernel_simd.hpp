// The search loop shared by the vector kernels. Each kernel's translation unit, built for its
// instruction set, instantiates it with its own operations (`Isa`, in an anonymous namespace).
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstring>

#include "binary_index.hpp"

namespace bearnav::matching {

// Isa provides: type V of kLanes 32-bit lanes; ones() (all bits set); load(p);
// distances<kWords>(block, query, words) (Hamming distance of the query to each lane's
// descriptor); key(distance, bits, order) = distance << bits | order; outside(first, begin, end)
// (all ones in the lanes whose position first + lane is outside [begin, end), zero elsewhere);
// bit_or, min_u32, max_u32 and store(p, v). For floats: type F of kLanes floats; fzero(), fload(p)
// (32-bit words as floats), fbroadcast(word), fsub, fmadd(a, b, c) = a * b + c, fstore(p, f).
template <class Isa, int kWords>
void scan_blocks(const uint32_t* query, const Train& train, int begin, int end,
                 uint32_t keys[2]) {
  using V = typename Isa::V;
  constexpr int kLanes = Isa::kLanes;
  const int words = kWords ? kWords : train.words;
  V first = Isa::ones(), second = Isa::ones();
  for (int b = begin / kLanes, last = (end - 1) / kLanes; b <= last && begin < end; ++b) {
    const int at = b * kLanes;
    const uint32_t* block = train.data.data() + static_cast<size_t>(at) * words;
    V key = Isa::key(Isa::template distances<kWords>(block, query, words), train.index_bits,
                     train.order.data() + at);
    if (at < begin || at + kLanes > end) key = Isa::bit_or(key, Isa::outside(at, begin, end));
    // keep each lane's two smallest keys
    const V larger = Isa::max_u32(first, key);
    first = Isa::min_u32(first, key);
    second = Isa::min_u32(second, larger);
  }
  uint32_t firsts[kLanes], seconds[kLanes];
  Isa::store(firsts, first);
  Isa::store(seconds, second);
  reduce_lanes(firsts, seconds, kLanes, keys);
}

// The common descriptor lengths (32 and 64 bytes) get loops the compiler unrolls.
template <class Isa>
void nearest_two_blocks(const uint32_t* query, const Train& train, int begin, int end,
                        uint32_t keys[2]) {
  switch (train.words) {
    case 8: return scan_blocks<Isa, 8>(query, train, begin, end, keys);
    case 16: return scan_blocks<Isa, 16>(query, train, begin, end, keys);
    default: return scan_blocks<Isa, 0>(query, train, begin, end, keys);
  }
}

template <class Isa, int kWords>
void scan_squared_l2(const uint32_t* query, const Train& train, int begin, int end, float* out) {
  using F = typename Isa::F;
  constexpr int kLanes = Isa::kLanes;
  const int words = kWords ? kWords : train.words;  // even
  for (int b = begin / kLanes, last = (end - 1) / kLanes; b <= last && begin < end; ++b) {
    const int at = b * kLanes;
    const uint32_t* block = train.data.data() + static_cast<size_t>(at) * words;
    auto difference = [&](int w) {
      return Isa::fsub(Isa::fload(block + w * kLanes), Isa::fbroadcast(query[w]));
    };
    // four sums, so that the additions do not wait on each other
    F s0 = Isa::fzero(), s1 = Isa::fzero(), s2 = Isa::fzero(), s3 = Isa::fzero();
    int w = 0;
    for (; w + 4 <= words; w += 4) {
      const F d0 = difference(w), d1 = difference(w + 1), d2 = difference(w + 2),
              d3 = difference(w + 3);
      s0 = Isa::fmadd(d0, d0, s0);
      s1 = Isa::fmadd(d1, d1, s1);
      s2 = Isa::fmadd(d2, d2, s2);
      s3 = Isa::fmadd(d3, d3, s3);
    }
    if (w < words) {  // words is even: two are left
      const F d0 = difference(w), d1 = difference(w + 1);
      s0 = Isa::fmadd(d0, d0, s0);
      s1 = Isa::fmadd(d1, d1, s1);
    }
    const F sum = Isa::fadd(Isa::fadd(s0, s1), Isa::fadd(s2, s3));
    const int from = std::max(at, begin), to = std::min(at + kLanes, end);
    if (from == at && to == at + kLanes) {
      Isa::fstore(out + (at - begin), sum);
    } else {
      float lanes[kLanes];
      Isa::fstore(lanes, sum);
      std::copy(lanes + (from - at), lanes + (to - at), out + (from - begin));
    }
  }
}

// SURF's 64 and 128 values get loops the compiler unrolls.
template <class Isa>
void squared_l2_blocks(const uint32_t* query, const Train& train, int begin, int end, float* out) {
  switch (train.words) {
    case 64: return scan_squared_l2<Isa, 64>(query, train, begin, end, out);
    case 128: return scan_squared_l2<Isa, 128>(query, train, begin, end, out);
    default: return scan_squared_l2<Isa, 0>(query, train, begin, end, out);
  }
}

inline float as_float(uint32_t word) {
  float f;
  std::memcpy(&f, &word, 4);
  return f;
}

}  // namespace bearnav::matching
