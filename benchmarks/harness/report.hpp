#pragma once
#include <filesystem>
#include <string>

#include "runner.hpp"

namespace bearnav::bench {

// `value` with `decimals` digits after the point; "" for NaN (an empty cell).
std::string fixed(double value, int decimals);

// Throws Error naming the file when it cannot be written.
void write_text(const std::filesystem::path& file, const std::string& text);

// Writes into `out`: pairs.csv (every pair), summary.csv and summary.md (per pipeline, dataset and
// condition), breakdown.csv (by place and by session pair) and the PNG figures. Returns the
// Markdown summary so the caller can print it.
std::string write_report(const std::filesystem::path& out, const BenchConfig& bench,
                         const std::vector<Dataset>& datasets,
                         const std::vector<PairResult>& results);

}  // namespace bearnav::bench
