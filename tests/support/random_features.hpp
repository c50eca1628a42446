#pragma once
// Random ORB-like features (32-byte binary descriptors) for the tests of learned maps.
#include <cstdint>

#include "bearnav/features.hpp"
#include "bearnav/random.hpp"

namespace bearnav::test {

// `count` keypoints with x in [x_min, x_min + x_span), y in [0, 240) and responses of 1 to 1000.
inline Features random_features(int count, std::uint64_t seed, unsigned x_min = 0,
                                unsigned x_span = 320) {
  SplitMix64 random(seed);
  Features f;
  f.info = {cv::NORM_HAMMING, CV_8U, 32};
  for (int i = 0; i < count; ++i)
    f.keypoints.emplace_back(cv::Point2f(float(x_min + random.next() % x_span),
                                         float(random.next() % 240)),
                             7.f, 0.f, float(1 + random.next() % 1000));
  f.descriptors.create(count, 32, CV_8U);
  for (std::size_t i = 0; i < f.descriptors.total(); ++i)
    f.descriptors.data[i] = static_cast<unsigned char>(random.next());
  return f;
}

}  // namespace bearnav::test
