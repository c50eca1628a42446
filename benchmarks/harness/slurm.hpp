#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace bearnav::bench {

// A bench split into shards as plain command lines: one per shard, then the merge. Any engine that
// runs one command per task can run them; Slurm is one (write_slurm_jobs).
struct ShardedJob {
  std::filesystem::path executable;  // bearnav-bench, absolute
  std::vector<std::filesystem::path> datasets;
  std::filesystem::path config;
  std::filesystem::path out;  // shards go to out/shards/K-of-N, the merged report to out
  int count = 1;
  int threads = 0;  // per shard; 0: as many as the engine gives the task (SLURM_CPUS_PER_TASK)
};

std::filesystem::path shard_folder(const ShardedJob& job, int index);
// `index` is a number or a shell word that expands to one, such as "${SLURM_ARRAY_TASK_ID}".
std::string shard_command(const ShardedJob& job, const std::string& index,
                          const std::string& threads);
std::string merge_command(const ShardedJob& job);

// Writes out/commands.txt (the N shard commands and the merge command, one per line) and, in
// out/slurm/: bench.sbatch (a job array of N tasks), merge.sbatch (afterok on the array) and
// submit.sh, which submits both. Logs go to out/slurm/logs/. `sbatch_options` are extra sbatch
// options for both jobs, split at spaces ("--partition=short --time=2:00:00"). Returns the path
// of submit.sh.
std::filesystem::path write_slurm_jobs(const ShardedJob& job, const std::string& sbatch_options);

// Runs submit.sh; throws Error when sbatch is not on PATH or a submission fails.
void submit_slurm_jobs(const std::filesystem::path& submit_script);

}  // namespace bearnav::bench
