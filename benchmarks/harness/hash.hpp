#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace bearnav::bench {

// FNV-1a, 64 bits: the same value on every machine and compiler, so it seeds the noise of a
// synthetic view by the image rather than by the schedule, and fingerprints the files a shard was
// made from. Not a cryptographic hash: it tells mistakes apart, not forgeries.
constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;

inline std::uint64_t fnv1a_append(std::uint64_t h, const void* data, size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ bytes[i]) * 1099511628211ull;
  return h;
}

inline std::uint64_t fnv1a(std::string_view text, std::uint64_t seed = 0) {
  return fnv1a_append(kFnvOffset ^ seed, text.data(), text.size());
}

inline std::string hex64(std::uint64_t h) {
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(h));
  return text;
}

}  // namespace bearnav::bench
