#pragma once
// What the closed-loop experiments share: the shipped frontends and the simulated worlds.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace bearnav::experiments {

struct Frontend {
  std::string name;
  nlohmann::json feature;
};
inline const std::vector<Frontend>& shipped_frontends() {
  static const std::vector<Frontend> frontends = {
      {"orb", {{"detector", "orb"}}},
      {"agast+brief", {{"detector", "agast"}, {"descriptor", "brief"}}},
      {"surf", {{"detector", "surf"}}}};
  return frontends;
}

// The paper's displacements at the start of the repeat: 1 m (here sideways, outwards) and 0.9 m
// longitudinal (behind the start) + 0.8 m lateral.
struct Offset {
  std::string name;
  double x, y;
};
inline const std::vector<Offset>& paper_offsets() {
  static const std::vector<Offset> offsets = {{"1m", 0.0, -1.0}, {"0.9m+0.8m", -0.9, -0.8}};
  return offsets;
}

// The paper ran the lemniscate in a larger hall than the oval, with landmarks farther away, and
// explains its slower convergence by that; the simulated worlds differ the same way.
inline nlohmann::json world_of(const std::string& path) {
  if (path == "lemniscate") return {{"min_distance", 4.0}, {"max_distance", 12.0}};
  return nlohmann::json::object();
}

// `bearnav experiment robustness ...`: argv[0] is "robustness".
int robustness_main(int argc, char** argv);

}  // namespace bearnav::experiments
