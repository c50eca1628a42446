#include "slurm.hpp"

#include <sys/wait.h>

#include <cstdlib>
#include <sstream>

#include "bearnav/error.hpp"
#include "report.hpp"

namespace fs = std::filesystem;

namespace bearnav::bench {
namespace {

// Single quotes keep every character as it is; a quote inside becomes '\''.
std::string quoted(const std::string& word) {
  std::string text = "'";
  for (char c : word) text += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return text + "'";
}

std::string quoted(const fs::path& path) { return quoted(path.string()); }

std::vector<std::string> split_words(const std::string& text) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string word; in >> word;) words.push_back(word);
  return words;
}

void make_executable(const fs::path& file) {
  std::error_code error;
  fs::permissions(file, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add, error);
  if (error) throw Error(file.string() + ": cannot make it executable (" + error.message() + ")");
}

// Jobs start in the folder the jobs were written from, where relative plugin_paths resolve.
std::string sbatch_header(const std::string& name, const std::string& log,
                          const std::vector<std::string>& extra) {
  std::string text = "#SBATCH --job-name=" + name + "\n#SBATCH --output=" + log +
                     "\n#SBATCH --chdir=" + fs::current_path().string() + "\n";
  for (const std::string& option : extra) text += "#SBATCH " + option + "\n";
  return text;
}

}  // namespace

fs::path shard_folder(const ShardedJob& job, int index) {
  return job.out / "shards" / (std::to_string(index) + "-of-" + std::to_string(job.count));
}

std::string shard_command(const ShardedJob& job, const std::string& index,
                          const std::string& threads) {
  std::string command = quoted(job.executable);
  for (const fs::path& dataset : job.datasets) command += " --dataset " + quoted(dataset);
  const std::string count = std::to_string(job.count);
  command += " --config " + quoted(job.config) + " --threads " + threads + " --shard \"" + index +
             "/" + count + "\" --out " + quoted((job.out / "shards").string() + "/") + "\"" +
             index + "-of-" + count + "\"";
  return command;
}

std::string merge_command(const ShardedJob& job) {
  std::string command = quoted(job.executable) + " merge";
  for (int k = 1; k <= job.count; ++k) command += " " + quoted(shard_folder(job, k));
  return command + " --out " + quoted(job.out);
}

fs::path write_slurm_jobs(const ShardedJob& job, const std::string& sbatch_options) {
  const fs::path slurm = job.out / "slurm", logs = slurm / "logs";
  std::error_code error;
  fs::create_directories(logs, error);
  if (error) throw Error(logs.string() + ": cannot create the folder (" + error.message() + ")");
  const std::vector<std::string> extra = split_words(sbatch_options);
  const std::string count = std::to_string(job.count);
  const std::string fixed_threads = std::to_string(job.threads);

  std::string commands;
  for (int k = 1; k <= job.count; ++k)
    commands += shard_command(job, std::to_string(k), job.threads > 0 ? fixed_threads : "1") + "\n";
  write_text(job.out / "commands.txt", commands + merge_command(job) + "\n");

  const fs::path bench = slurm / "bench.sbatch";
  write_text(bench,
             "#!/bin/bash\n"
             "# Written by bearnav bench --slurm " + count + ": task K of the array runs shard K/" +
                 count + " of the bench\n# into " + shard_folder(job, 1).parent_path().string() +
                 "/K-of-" + count + "; merge.sbatch runs once all have succeeded.\n" +
                 sbatch_header("bearnav-bench", (logs / "shard-%A_%a.out").string(), extra) +
                 "#SBATCH --array=1-" + count + "\nset -euo pipefail\nexec " +
                 shard_command(job, "${SLURM_ARRAY_TASK_ID}",
                               job.threads > 0 ? fixed_threads : "\"${SLURM_CPUS_PER_TASK:-1}\"") +
                 "\n");
  const fs::path merge = slurm / "merge.sbatch";
  write_text(merge,
             "#!/bin/bash\n"
             "# Written by bearnav bench --slurm " + count + ": merges the " + count +
                 " shards into the report in " + job.out.string() + ".\n" +
                 sbatch_header("bearnav-bench-merge", (logs / "merge-%j.out").string(), extra) +
                 "# A failed shard cancels the merge instead of leaving it pending.\n"
                 "#SBATCH --kill-on-invalid-dep=yes\nset -euo pipefail\nexec " +
                 merge_command(job) + "\n");
  const fs::path submit = slurm / "submit.sh";
  write_text(submit,
             "#!/bin/bash\n"
             "# Submits the shards as one job array and the merge as a job that waits for all of\n"
             "# them to succeed (afterok).\n"
             "set -euo pipefail\n"
             "array=$(sbatch --parsable " + quoted(bench) + ")\n"
             "array=${array%%;*}  # --parsable prints JOBID or JOBID;CLUSTER\n"
             "merge=$(sbatch --parsable --dependency=afterok:\"$array\" " + quoted(merge) + ")\n"
             "merge=${merge%%;*}\n"
             "echo \"bearnav bench: submitted job array $array (" + count +
                 " shards) and merge job $merge; logs in " + logs.string() + "\"\n");
  for (const fs::path& file : {bench, merge, submit}) make_executable(file);
  return submit;
}

void submit_slurm_jobs(const fs::path& submit_script) {
  if (std::system("command -v sbatch > /dev/null 2>&1") != 0)
    throw Error("--submit: sbatch not found on PATH; the jobs are written, submit them with " +
                submit_script.string() + " where Slurm is installed");
  const int status = std::system(("bash " + quoted(submit_script)).c_str());
  if (status != 0)
    throw Error("--submit: " + submit_script.string() + " failed (exit status " +
                std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                "); see sbatch's message above");
}

}  // namespace bearnav::bench
