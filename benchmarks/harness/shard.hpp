#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_config.hpp"
#include "dataset.hpp"
#include "runner.hpp"

namespace bearnav::bench {

// Shard K of N, K counted from 1 as Slurm's array task ids are.
struct ShardId {
  int index = 1, count = 1;
};

// Parses "K/N"; throws Error naming `option` and the text.
ShardId parse_shard_id(const std::string& text, const std::string& option);

// The smallest piece of work a shard takes: the pairs of one dataset that share a map image, for
// every pipeline of one frontend and under every condition. A shard then extracts the map image
// once for all its pairs, and a view it shares with other units of the same frontend once too.
struct WorkUnit {
  int frontend = 0, dataset = 0, map_image = 0;
  std::vector<int> pairs;
};

// Units dealt to shards as runs of units that share images, balanced by expected cost (integer
// microseconds on the machine that made the README's figures: extraction by image area, matching
// by the square of the detector's max_features; an image a shard already extracts is free).
// Deterministic: the same config and datasets give the same plan everywhere.
struct ShardPlan {
  std::vector<WorkUnit> units;
  std::vector<std::vector<int>> shard_units;  // per shard (0-based), indices into units
  std::vector<std::int64_t> shard_costs;
  std::vector<size_t> shard_extractions;  // images each shard extracts, per frontend and condition
  size_t extractions = 0;                 // the same for a single run
};

// Needs only the datasets' pair lists, not their images.
ShardPlan plan_shards(const BenchConfig& bench, const std::vector<Dataset>& datasets, int count);

// What shard `id` runs, and which images of dataset `d` it reads.
Selection shard_selection(const ShardPlan& plan, const BenchConfig& bench, const ShardId& id,
                          const std::vector<Dataset>& datasets);
std::vector<bool> shard_images(const ShardPlan& plan, const ShardId& id, const Dataset& dataset,
                               int d);

// What a shard was made from, recorded in its folder so that a merge can tell shards apart.
struct ShardRun {
  ShardId id;
  std::filesystem::path config_file;
  int threads = 1;
  double wall_s = 0.0;
};

// Writes into `out`: results.csv (every result at full precision), a copy of the bench config and
// of each dataset's dataset.json and pairs.csv, and last shard.json (shard identity, hashes of
// the config, the dataset files and the pixels of every image read). A folder without a readable
// shard.json is not a finished shard.
void write_shard(const std::filesystem::path& out, const ShardRun& run,
                 const std::vector<Dataset>& datasets, const std::vector<PairResult>& results);

// Removes a previous run's shard.json, so that a shard killed half-way is not taken for finished.
void start_shard(const std::filesystem::path& out);

struct MergedShards {
  BenchConfig bench;
  std::vector<Dataset> datasets;  // without images
  std::vector<PairResult> results;  // in run_benchmark's order
  std::vector<double> wall_s;       // per shard, 1..N
};

// Reads shard folders in any order. Throws a one-line Error naming the folder for: a folder that
// is not a finished shard, a missing or duplicated shard, shards of different counts, bench
// configs or datasets, and results that are not the shard's part of the plan.
MergedShards merge_shards(const std::vector<std::filesystem::path>& folders);

}  // namespace bearnav::bench
