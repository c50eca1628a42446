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

#include "bearnav/error.hpp"
#include "bench_config.hpp"
#include "dataset.hpp"
#include "report.hpp"
#include "runner.hpp"

namespace fs = std::filesystem;

namespace {

const char* const kUsage =
    "usage: bearnav bench --dataset DIR [--dataset DIR ...] --config BENCH.json [--out DIR] "
    "[--threads N]\n"
    "\n"
    "Runs every pipeline of BENCH.json on every pair of every dataset (a folder with dataset.json\n"
    "and pairs.csv) and writes into DIR (default bench-results): pairs.csv, summary.csv,\n"
    "summary.md, breakdown.csv and PNG figures. Example configs: configs/bench/.\n"
    "  --threads N   workers (default: the config's \"threads\", 0 = one per core)\n";

struct Options {
  std::vector<fs::path> datasets;
  fs::path config;
  fs::path out = "bench-results";
  int threads = -1;
};

// Returns false after printing the help.
bool parse(int argc, char** argv, Options& options) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return false;
    }
    if (arg != "--dataset" && arg != "--config" && arg != "--out" && arg != "--threads")
      throw bearnav::Error("bearnav bench: unknown argument '" + arg + "'; see --help");
    if (i + 1 >= argc) throw bearnav::Error("bearnav bench: " + arg + " needs a value");
    const std::string value = argv[++i];
    if (arg == "--dataset") options.datasets.emplace_back(value);
    if (arg == "--config") options.config = value;
    if (arg == "--out") options.out = value;
    if (arg == "--threads") {
      try {
        options.threads = std::stoi(value);
      } catch (const std::exception&) {
        options.threads = -1;
      }
      if (options.threads < 1)
        throw bearnav::Error("bearnav bench: --threads: expected a positive integer, got '" +
                             value + "'");
    }
  }
  if (options.datasets.empty())
    throw bearnav::Error("bearnav bench: --dataset: expected at least one dataset folder");
  if (options.config.empty())
    throw bearnav::Error("bearnav bench: --config: expected a bench config file");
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
  fs::create_directories(options.out, ec);
  if (ec || !fs::is_directory(options.out))
    throw bearnav::Error(options.out.string() + ": cannot create the output folder (" +
                         ec.message() + ")");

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
