#pragma once
#include <functional>
#include <vector>

#include "bench_config.hpp"
#include "dataset.hpp"

namespace bearnav::bench {

// The outcome for one pipeline on one pair under one condition.
struct PairResult {
  int pipeline = 0, dataset = 0, condition = 0, pair = 0;
  bool conclusive = false;
  double shift_px = 0.0;
  double error_px = 0.0;  // estimate minus ground truth; meaningless when inconclusive
  int support = 0;
  int considered = 0;  // matches that voted
  int runner_up = 0;   // support of the strongest other peak
  int matches = 0;
  int map_features = 0, view_features = 0;
  // Extraction times are those of the two images (each extracted once and reused).
  double detect_ms = 0.0, describe_ms = 0.0, match_ms = 0.0, vote_ms = 0.0;
};

// For each pipeline, the index of its frontend: pipelines that differ only in matching or voting
// share one, and so share their features.
std::vector<int> frontend_groups(const BenchConfig& bench);

// Whether a pipeline runs on a pair of a dataset (under every condition); empty: all of them.
using Selection = std::function<bool(int pipeline, int dataset, int pair)>;

// Runs every pipeline on every pair of every dataset under every condition, on `threads` workers.
// Each image is extracted once per frontend and condition with a frontend made for it alone, and
// each pair is voted on with a fresh voting object, so plugins that adapt from frame to frame
// give the same results whatever the schedule or the selection. Results come in a fixed order:
// pipeline, dataset, condition, pair.
std::vector<PairResult> run_benchmark(const BenchConfig& bench,
                                      const std::vector<Dataset>& datasets, int threads,
                                      const Selection& selected = {});

}  // namespace bearnav::bench
