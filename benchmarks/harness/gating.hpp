#pragma once
#include <string>
#include <vector>

#include "runner.hpp"

namespace bearnav::bench {

// How well the vote's peak measures (support fraction, runner-up ratio) separate right from wrong
// conclusive estimates: AUC per pipeline and dataset, the error rate among the estimates kept at
// candidate thresholds (CSV), and a threshold chosen on each dataset by a fixed rule and reported
// on every other one (Markdown), all under the first condition (the recorded views). The
// Markdown is empty when fewer than two datasets were run.
struct GatingReport {
  std::string csv, markdown;
};
GatingReport gating_report(const BenchConfig& bench, const std::vector<Dataset>& datasets,
                           const std::vector<PairResult>& results);

}  // namespace bearnav::bench
