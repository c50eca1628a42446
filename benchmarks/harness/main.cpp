// bearnav-bench: how often, how badly and how fast each configured pipeline gets the heading
// wrong on recorded pair sets. `bearnav bench ...` runs it.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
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
#include "shard.hpp"
#include "slurm.hpp"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::vector<fs::path> datasets;
  fs::path config;
  fs::path out;
  int threads = -1;  // the config's "threads"
  std::optional<bearnav::bench::ShardId> shard;
  int slurm = 0;  // shards to write as a Slurm job array; 0: run here
  std::string slurm_options;
  bool submit = false;
};

// Returns false after printing the help.
bool parse(int argc, char** argv, Options& options) {
  bearnav::cli::Args args(
      "bearnav bench --dataset DIR [--dataset DIR ...] --config BENCH.json [--out DIR] "
      "[--threads N] [--shard K/N | --slurm N [--slurm-opts \"...\"] [--submit]]\n"
      "       bearnav bench merge SHARD_DIR... --out DIR",
      "Runs every pipeline of BENCH.json on every pair of every dataset (a folder with "
      "dataset.json and pairs.csv) and writes into the output folder: pairs.csv, summary.csv, "
      "summary.md, breakdown.csv and PNG figures. Example configs: configs/bench/. With --shard "
      "K/N it runs part K of N of the work and writes it for `bearnav bench merge`, which writes "
      "the report of the whole; --slurm N writes the N shards and the merge as Slurm jobs.");
  args.repeated_option("dataset", "DIR", "a pair set: a folder with dataset.json and pairs.csv")
      .option("config", "BENCH.json", "the pipelines and conditions to run")
      .option("out", "DIR", "output folder", "bench-results")
      .option("threads", "N", "workers (default: the config's \"threads\", 0 = one per core)")
      .option("shard", "K/N", "run only shard K of N (pairs grouped by map image, balanced by "
                              "expected cost) and write it to the output folder for merging")
      .option("slurm", "N", "write DIR/slurm/bench.sbatch (a job array of N shards), merge.sbatch "
                            "(runs after all succeed) and submit.sh; DIR/commands.txt has the "
                            "same as plain command lines for any other engine")
      .option("slurm-opts", "\"...\"", "extra sbatch options for both jobs, e.g. "
                                       "\"--partition=short --time=1:00:00 --cpus-per-task=4\"")
      .flag("submit", "with --slurm: submit the jobs with sbatch");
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
  if (args.has("shard")) options.shard = bearnav::bench::parse_shard_id(args.get("shard"), "--shard");
  if (args.has("slurm")) {
    options.slurm = args.get_int("slurm");
    if (options.slurm < 1)
      throw bearnav::Error("--slurm: expected a positive number of shards, got '" +
                           args.get("slurm") + "'");
    if (options.shard) throw bearnav::Error("--slurm: cannot be combined with --shard");
  }
  options.slurm_options = args.get_optional("slurm-opts").value_or("");
  options.submit = args.flag_set("submit");
  if ((options.submit || args.has("slurm-opts")) && !options.slurm)
    throw bearnav::Error(std::string(options.submit ? "--submit" : "--slurm-opts") +
                         ": expected --slurm N as well");
  return true;
}

void create_folder(const fs::path& folder) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec || !fs::is_directory(folder))
    throw bearnav::Error(folder.string() + ": cannot create the output folder (" + ec.message() +
                         ")");
}

fs::path absolute_path(const fs::path& path) { return fs::absolute(path).lexically_normal(); }

int write_slurm(const Options& options, const bearnav::bench::BenchConfig& bench,
                const std::vector<bearnav::bench::Dataset>& datasets) {
  const auto plan = bearnav::bench::plan_shards(bench, datasets, options.slurm);
  if (static_cast<size_t>(options.slurm) > plan.units.size())
    throw bearnav::Error("--slurm: " + std::to_string(options.slurm) + " shards, but this bench "
                         "has " + std::to_string(plan.units.size()) + " units of work (pairs "
                         "that share a map image, per frontend); expected at most that many");
  bearnav::bench::ShardedJob job;
  job.executable = absolute_path(fs::read_symlink("/proc/self/exe"));
  for (const fs::path& folder : options.datasets) job.datasets.push_back(absolute_path(folder));
  job.config = absolute_path(options.config);
  job.out = absolute_path(options.out);
  job.count = options.slurm;
  job.threads = std::max(0, options.threads);
  create_folder(job.out);
  const fs::path submit = bearnav::bench::write_slurm_jobs(job, options.slurm_options);
  const auto [least, most] =
      std::minmax_element(plan.shard_costs.begin(), plan.shard_costs.end());
  std::fprintf(stderr,
               "bearnav bench: %d shards of %zu units (%.1f-%.1f s each on one core by the "
               "planner's cost model); jobs in %s, commands in %s\n",
               options.slurm, plan.units.size(), *least / 1e6, *most / 1e6,
               submit.parent_path().string().c_str(), (job.out / "commands.txt").string().c_str());
  if (options.submit) bearnav::bench::submit_slurm_jobs(submit);
  else std::fprintf(stderr, "bearnav bench: submit with %s\n", submit.string().c_str());
  return 0;
}

int run_merge(int argc, char** argv) {
  bearnav::cli::Args args(
      "bearnav bench merge SHARD_DIR... --out DIR",
      "Merges the folders written by `bearnav bench --shard K/N` (every K once, any order) into "
      "the report a single run writes: the same pairs.csv, summary.csv, summary.md, "
      "breakdown.csv and figures, to the digit except the timing columns.");
  args.positional_list("SHARD_DIR", "a folder written by bearnav bench --shard K/N")
      .option("out", "DIR", "output folder", "bench-results");
  if (!args.parse(argc, argv)) return 0;
  std::vector<fs::path> folders;
  for (const std::string& folder : args.list("SHARD_DIR")) folders.emplace_back(folder);
  if (folders.empty()) throw bearnav::Error("merge: expected the shard folders to merge");
  const fs::path out = args.get("out");
  const auto merged = bearnav::bench::merge_shards(folders);
  create_folder(out);
  std::cout << bearnav::bench::write_report(out, merged.bench, merged.datasets, merged.results);
  const auto [least, most] = std::minmax_element(merged.wall_s.begin(), merged.wall_s.end());
  std::fprintf(stderr, "bearnav bench: merged %zu shards, %zu results (shards took %.1f-%.1f s); "
               "report in %s\n", merged.wall_s.size(), merged.results.size(), *least, *most,
               out.string().c_str());
  return 0;
}

int run(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "merge") return run_merge(argc - 1, argv + 1);
  Options options;
  if (!parse(argc, argv, options)) return 0;

  // Everything that can be wrong with the input is found before the long part starts. A shard
  // reads only the images it needs, and writing jobs none.
  const bearnav::bench::BenchConfig bench = bearnav::bench::load_bench_config(options.config);
  const bool whole = !options.shard && !options.slurm;
  std::vector<bearnav::bench::Dataset> datasets;
  for (const fs::path& folder : options.datasets)
    datasets.push_back(bearnav::bench::load_dataset(folder, whole));
  for (size_t i = 0; i < datasets.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (datasets[i].name == datasets[j].name)
        throw bearnav::Error((datasets[i].folder / "dataset.json").string() + ": /name: \"" +
                             datasets[i].name + "\" is also the name of " +
                             datasets[j].folder.string() + "; expected distinct dataset names");
  if (options.slurm) return write_slurm(options, bench, datasets);

  std::error_code ec;
  if (fs::exists(options.out, ec) && !fs::is_directory(options.out, ec))
    throw bearnav::Error(options.out.string() + ": --out: exists and is not a folder");
  bearnav::bench::Selection selected;
  std::optional<bearnav::bench::ShardPlan> plan;
  if (options.shard) {
    plan = bearnav::bench::plan_shards(bench, datasets, options.shard->count);
    selected = bearnav::bench::shard_selection(*plan, bench, *options.shard, datasets);
    for (size_t d = 0; d < datasets.size(); ++d)
      bearnav::bench::read_images(datasets[d], bearnav::bench::shard_images(
                                                   *plan, *options.shard, datasets[d], d));
    // A shard marks its folder unfinished at once, so that a merge never takes a killed one.
    create_folder(options.out);
    bearnav::bench::start_shard(options.out);
  }

  int threads = options.threads > 0 ? options.threads : bench.threads;
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  size_t pairs = 0;
  for (const auto& d : datasets) pairs += d.pairs.size();
  if (options.shard)
    std::fprintf(stderr,
                 "bearnav bench: shard %d/%d: %zu of %zu units of work, %zu of %zu extractions, "
                 "on %d threads\n",
                 options.shard->index, options.shard->count,
                 plan->shard_units[options.shard->index - 1].size(), plan->units.size(),
                 plan->shard_extractions[options.shard->index - 1], plan->extractions, threads);
  else
    std::fprintf(stderr,
                 "bearnav bench: %zu pipelines x %zu conditions x %zu pairs on %d threads\n",
                 bench.pipelines.size(), bench.conditions.size(), pairs, threads);

  // Parallelism is over pairs; OpenCV's own threads on top would only contend for the same cores
  // and blur the per-image times.
  cv::setNumThreads(1);
  const auto start = std::chrono::steady_clock::now();
  const auto results = bearnav::bench::run_benchmark(bench, datasets, threads, selected);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (options.shard) {
    bearnav::bench::write_shard(options.out, {*options.shard, options.config, threads, seconds},
                                datasets, results);
    std::fprintf(stderr, "bearnav bench: shard %d/%d: %zu results in %.1f s; in %s\n",
                 options.shard->index, options.shard->count, results.size(), seconds,
                 options.out.string().c_str());
    return 0;
  }
  // Created only now, so that a run that fails leaves no empty output folder behind.
  create_folder(options.out);
  std::cout << bearnav::bench::write_report(options.out, bench, datasets, results);
  std::fprintf(stderr, "bearnav bench: %zu results in %.1f s; report in %s\n", results.size(),
               seconds, options.out.string().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return bearnav::cli::run_command("bearnav bench", [&] { return run(argc, argv); });
}
