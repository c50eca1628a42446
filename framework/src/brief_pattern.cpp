#include "bearnav/brief_pattern.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bearnav/error.hpp"
#include "bearnav/file_io.hpp"

namespace bearnav::brief {
namespace {

using bearnav::SplitMix64;

// A normal deviate as the Irwin-Hall sum of 12 uniforms minus 6 (unit variance, CDF within
// 0.0025 of the normal's; its +-6 sigma bound is far beyond the patch edge at 2.5 sigma). Done in
// integers so that no floating-point library function can make two machines disagree: returns
// round(deviate * sigma) with sigma = numerator / denominator.
int rounded_normal(SplitMix64& random, std::int64_t sigma_numerator,
                   std::int64_t sigma_denominator) {
  std::int64_t sum = 0;
  // 32-bit uniforms keep the sum, scaled by sigma, well inside 64 bits
  for (int i = 0; i < 12; ++i) sum += static_cast<std::int64_t>(random.next() >> 32);
  const std::int64_t centred = sum - (std::int64_t{6} << 32);  // deviate * 2^32
  const std::int64_t scaled = centred * sigma_numerator;
  const std::int64_t unit = sigma_denominator << 32;
  const std::int64_t magnitude = (std::llabs(scaled) + unit / 2) / unit;
  return static_cast<int>(scaled < 0 ? -magnitude : magnitude);
}

cv::Point draw_point(SplitMix64& random, int patch_size, int radius) {
  // sigma = S / 5, i.e. variance S^2 / 25 as in the paper
  for (;;) {
    const int x = rounded_normal(random, patch_size, 5);
    const int y = rounded_normal(random, patch_size, 5);
    if (std::abs(x) <= radius && std::abs(y) <= radius) return {x, y};
  }
}

}  // namespace

int pattern_radius(int patch_size) { return (patch_size - 1) / 2; }

IntensityTest random_test(SplitMix64& random, int patch_size) {
  const int radius = pattern_radius(patch_size);
  for (;;) {
    const cv::Point x = draw_point(random, patch_size, radius);
    const cv::Point y = draw_point(random, patch_size, radius);
    // a point compared with itself would be a bit that is always 0
    if (x != y) return {x, y};
  }
}

std::vector<IntensityTest> gaussian_test_pattern(int tests, int patch_size, std::uint64_t seed) {
  SplitMix64 random(seed);
  std::vector<IntensityTest> pattern;
  pattern.reserve(tests);
  while (static_cast<int>(pattern.size()) < tests) pattern.push_back(random_test(random, patch_size));
  return pattern;
}

namespace {

const nlohmann::json& field(const nlohmann::json& document, const std::string& key,
                            const std::string& origin) {
  if (!document.contains(key))
    throw Error(origin + ": /" + key + ": missing; a pattern file has \"name\", \"bytes\", "
                "\"pairs\", \"trained_on\", \"seed\" and \"generations\"");
  return document[key];
}

std::string shown(const nlohmann::json& value) {
  std::string text = value.dump();
  return text.size() > 40 ? text.substr(0, 37) + "..." : text;
}

IntensityTest parse_pair(const nlohmann::json& value, const std::string& where, int max_offset) {
  const auto is_offset = [&](const nlohmann::json& c) {
    return c.is_number_integer() && std::llabs(c.get<long long>()) <= max_offset;
  };
  if (!value.is_array() || value.size() != 4 || !std::all_of(value.begin(), value.end(), is_offset))
    throw Error(where + ": expected [x1, y1, x2, y2], four integers within +-" +
                std::to_string(max_offset) + " px of the keypoint, got " + shown(value));
  const IntensityTest test{{value[0].get<int>(), value[1].get<int>()},
                           {value[2].get<int>(), value[3].get<int>()}};
  if (test.x == test.y)
    throw Error(where + ": compares a point with itself (a bit that is always 0), got " +
                shown(value));
  return test;
}

}  // namespace

PatternFile parse_pattern(const std::string& text, const std::string& origin, int max_offset) {
  const nlohmann::json document = parse_json(text, origin, false);
  if (!document.is_object())
    throw Error(origin + ": expected a JSON object (a pattern file), got " + shown(document));
  PatternFile pattern;
  const nlohmann::json& name = field(document, "name", origin);
  if (!name.is_string() || name.get<std::string>().empty())
    throw Error(origin + ": /name: expected a non-empty string, got " + shown(name));
  pattern.name = name.get<std::string>();
  const nlohmann::json& bytes = field(document, "bytes", origin);
  if (!bytes.is_number_integer() ||
      (bytes.get<long long>() != 16 && bytes.get<long long>() != 32 && bytes.get<long long>() != 64))
    throw Error(origin + ": /bytes: expected 16, 32 or 64, got " + shown(bytes));
  pattern.bytes = bytes.get<int>();
  const nlohmann::json& pairs = field(document, "pairs", origin);
  const size_t expected = static_cast<size_t>(pattern.bytes) * 8;
  if (!pairs.is_array() || pairs.size() != expected)
    throw Error(origin + ": /pairs: expected " + std::to_string(expected) + " pairs (8 per byte), got " +
                (pairs.is_array() ? std::to_string(pairs.size()) : shown(pairs)));
  for (size_t i = 0; i < pairs.size(); ++i)
    pattern.pairs.push_back(parse_pair(pairs[i], origin + ": /pairs/" + std::to_string(i), max_offset));
  const nlohmann::json& trained_on = field(document, "trained_on", origin);
  const bool names = trained_on.is_array() &&
      std::all_of(trained_on.begin(), trained_on.end(), [](const auto& v) { return v.is_string(); });
  if (!names)
    throw Error(origin + ": /trained_on: expected a list of dataset names, got " + shown(trained_on));
  pattern.trained_on = trained_on.get<std::vector<std::string>>();
  const nlohmann::json& seed = field(document, "seed", origin);
  if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<long long>() >= 0))
    throw Error(origin + ": /seed: expected a non-negative integer, got " + shown(seed));
  pattern.seed = seed.get<std::uint64_t>();
  const nlohmann::json& generations = field(document, "generations", origin);
  if (!generations.is_number_integer() || generations.get<long long>() < 0 ||
      generations.get<long long>() > 100000000)
    throw Error(origin + ": /generations: expected a non-negative integer, got " + shown(generations));
  pattern.generations = generations.get<int>();
  return pattern;
}

PatternFile read_pattern_file(const std::filesystem::path& file, int max_offset) {
  return parse_pattern(read_file(file, "pattern file"), file.string(), max_offset);
}

std::string pattern_json(const PatternFile& pattern) {
  std::ostringstream out;
  const nlohmann::json trained_on = pattern.trained_on;
  out << "{\n  \"name\": " << nlohmann::json(pattern.name).dump() << ",\n  \"bytes\": "
      << pattern.bytes << ",\n  \"trained_on\": " << trained_on.dump() << ",\n  \"seed\": "
      << pattern.seed << ",\n  \"generations\": " << pattern.generations
      << ",\n  \"pairs\": [\n";
  for (size_t i = 0; i < pattern.pairs.size(); ++i) {
    const IntensityTest& t = pattern.pairs[i];
    out << "    [" << t.x.x << ", " << t.x.y << ", " << t.y.x << ", " << t.y.y << "]"
        << (i + 1 < pattern.pairs.size() ? ",\n" : "\n");
  }
  out << "  ]\n}\n";
  return out.str();
}

std::string pattern_hash(const std::vector<IntensityTest>& pairs) {
  std::uint64_t h = 1469598103934665603ull;
  for (const IntensityTest& t : pairs)
    for (const int c : {t.x.x, t.x.y, t.y.x, t.y.y})
      for (int byte = 0; byte < 4; ++byte)
        h = (h ^ ((static_cast<std::uint32_t>(c) >> (8 * byte)) & 0xffu)) * 1099511628211ull;
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(h));
  return text;
}

}  // namespace bearnav::brief
