#pragma once
#include <vector>

namespace bearnav::sim {

// A path of robots/sim/paths/, compiled in: `json` is the file's text.
struct ShippedPath {
  const char* name;
  const char* json;
};

const std::vector<ShippedPath>& shipped_paths();

}  // namespace bearnav::sim
