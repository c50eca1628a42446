#pragma once
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bearnav/config.hpp"
#include "bearnav/registry.hpp"

namespace bearnav::bench {

// One pipeline to measure: a bearnav config, or one point of a parameter sweep over it.
struct PipelineRun {
  std::string label;   // unique, e.g. "orb" or "orb max_features=400"
  std::string family;  // the label in the bench config; sweep points share it
  std::string sweep_parameter;  // last token of the swept pointer ("max_features"), or ""
  double sweep_value = 0.0;     // the swept value when it is a number
  Config config;
  PluginRegistry registry;
};

// The recorded views, or the views under a synthetic photometric change (labelled as such).
struct Condition {
  std::string label;
  nlohmann::json transforms = nlohmann::json::array();
  bool synthetic() const { return !transforms.empty(); }
};

struct BenchConfig {
  std::vector<PipelineRun> pipelines;
  std::vector<Condition> conditions;
  std::uint64_t seed = 1;
  int threads = 0;  // 0: one per core
};

// Reads and checks everything: keys, labels, sweeps, transforms, and that every plugin a pipeline
// names exists and accepts its parameters. Throws Error "file: /pointer: problem".
BenchConfig load_bench_config(const std::filesystem::path& file);

}  // namespace bearnav::bench
