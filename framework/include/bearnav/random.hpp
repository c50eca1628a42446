#pragma once
#include <cstdint>

namespace bearnav {

// SplitMix64 (Steele, Lea and Flood 2014). Its output is fixed by its definition, so the same seed
// gives the same numbers on every platform, unlike the distributions of <random>: what is drawn
// from it (synthetic scenes, descriptor test patterns) is identical everywhere.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t state_;
};

}  // namespace bearnav
