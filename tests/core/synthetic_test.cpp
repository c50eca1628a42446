// Golden values of the generated scenes: the simulator's world and the built-in pairs are drawn from
// these textures, so a compiler that evaluated the drawing calls' arguments in another order (clang
// does, left to right) rendered another world and moved every published figure.
#include <gtest/gtest.h>

#include <cstdint>

#include "bearnav/synthetic.hpp"

namespace bearnav {
namespace {

std::uint64_t fnv1a(const cv::Mat& image) {
  std::uint64_t hash = 1469598103934665603ull;
  for (int r = 0; r < image.rows; ++r) {
    const unsigned char* row = image.ptr<unsigned char>(r);
    for (std::size_t c = 0; c < image.cols * image.elemSize(); ++c) {
      hash ^= row[c];
      hash *= 1099511628211ull;
    }
  }
  return hash;
}

// The values of the GCC build that made the published figures.
TEST(SyntheticScenes, TexturesAreTheSameWithEveryCompiler) {
  EXPECT_EQ(fnv1a(procedural_texture({320, 240}, 7)), 0xb5e20f8b33a78766ull);
  EXPECT_EQ(fnv1a(procedural_texture({512, 256}, 12345)), 0x785c9408752a7e7full);
}

TEST(SyntheticScenes, PairsAreTheSameWithEveryCompiler) {
  const SyntheticPair pair = synthetic_pair({320, 240}, 12, 5);
  EXPECT_EQ(fnv1a(pair.map), 0x70a13ac1e9d631f9ull);
  EXPECT_EQ(fnv1a(pair.view), 0xdf4c181157d1a445ull);
}

}  // namespace
}  // namespace bearnav
