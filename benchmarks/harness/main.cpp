// bearnav-bench: how often, how badly and how fast each configured pipeline gets the heading
// wrong on recorded pair sets. `bearnav bench ...` runs it.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "bearnav/cli_args.hpp"
#include "bearnav/error.hpp"
#include "bench_config.hpp"
#include "dataset.hpp"
#include "report.hpp"
#include "runner.hpp"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::vector<fs::path> datasets;
  fs::path config;
  fs::path out;
  int threads = -1;  // the config's "threads"
};

// Returns false after printing the help.
bool parse(int argc, char** argv, Options& options) {
  bearnav::cli::Args args(
      "bearnav bench --dataset DIR [--dataset DIR ...] --config BENCH.json [--out DIR] "
      "[--threads N]",
      "Runs every pipeline of BENCH.json on every pair of every dataset (a folder with "
      "dataset.json and pairs.csv) and writes into the output folder: pairs.csv, summary.csv, "
      "summary.md, breakdown.csv and PNG figures. Example configs: configs/bench/.");
  args.repeated_option("dataset", "DIR", "a pair set: a folder with dataset.json and pairs.csv")
      .option("config", "BENCH.json", "the pipelines and conditions to run")
      .option("out", "DIR", "output folder", "bench-results")
      .option("threads", "N", "workers (default: the config's \"threads\", 0 = one per core)");
  if (!args.parse(argc, argv)) return false;
  for (const std::string& folder : args.list("dataset")) options.datasets.emplace_back(folder);
  if (options.datasets.empty())
    throw bearnav::Error("--dataset: expected at least one dataset folder");
  if (!args.has("config")) throw bearnav::Error("--config: expected a bench config file");
  options.config = args.get("config");
  options.out = args.get("out");
  if (args.has("threads")) {
    options.threads = args.get_int("threads");
    if (options.threads < 1)
      throw bearnav::Error("--threads: expected a positive integer, got '" + args.get("threads") +
                           "'");
  }
  return true;
}

int run(int argc, char** argv) {
  Options options;
  if (!parse(argc, argv, options)) return 0;

  // Everything that can be wrong with the input is found before the long part starts.
  const bearnav::bench::BenchConfig bench = bearnav::bench::load_bench_config(options.config);
  std::vector<bearnav::bench::Dataset> datasets;
  for (const fs::path& folder : options.datasets)
    datasets.push_back(bearnav::bench::load_dataset(folder));
  for (size_t i = 0; i < datasets.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (datasets[i].name == datasets[j].name)
        throw bearnav::Error((datasets[i].folder / "dataset.json").string() + ": /name: \"" +
                             datasets[i].name + "\" is also the name of " +
                             datasets[j].folder.string() + "; expected distinct dataset names");
  std::error_code ec;
  if (fs::exists(options.out, ec) && !fs::is_directory(options.out, ec))
    throw bearnav::Error(options.out.string() + ": --out: exists and is not a folder");

  int threads = options.threads > 0 ? options.threads : bench.threads;
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  size_t pairs = 0;
  for (const auto& d : datasets) pairs += d.pairs.size();
  std::fprintf(stderr, "bearnav bench: %zu pipelines x %zu conditions x %zu pairs on %d threads\n",
               bench.pipelines.size(), bench.conditions.size(), pairs, threads);

  // Parallelism is over pairs; OpenCV's own threads on top would only contend for the same cores
  // and blur the per-image times.
  cv::setNumThreads(1);
  const auto start = std::chrono::steady_clock::now();
  const auto results = bearnav::bench::run_benchmark(bench, datasets, threads);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Created only now, so that a run that fails leaves no empty output folder behind.
  fs::create_directories(options.out, ec);
  if (ec || !fs::is_directory(options.out))
    throw bearnav::Error(options.out.string() + ": cannot create the output folder (" +
                         ec.message() + ")");
  std::cout << bearnav::bench::write_report(options.out, bench, datasets, results);
  std::fprintf(stderr, "bearnav bench: %zu results in %.1f s; report in %s\n", results.size(),
               seconds, options.out.string().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const bearnav::Error& e) {
    std::fprintf(stderr, "bearnav bench: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bearnav bench: internal error: %s\n", e.what());
    return 3;
  }
}
