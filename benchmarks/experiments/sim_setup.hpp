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

// The paper ran the lemniscate in a larger hall than the oval, with landmarks farther away, and
// explains its slower convergence by that; the simulated worlds differ the same way.
inline nlohmann::json world_of(const std::string& path) {
  if (path == "lemniscate") return {{"min_distance", 4.0}, {"max_distance", 12.0}};
  return nlohmann::json::object();
}

// `bearnav experiment robustness ...`: argv[0] is "robustness".
int robustness_main(int argc, char** argv);

}  // namespace bearnav::experiments
