#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bearnav/brief_pattern.hpp"
#include "bearnav/engine.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/synthetic.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

// A tiny pair set in the shared datasets' layout. Every pair is a true shift, except that the last
// row states a ground truth 150 px off the real one, so a working harness reports 1 error in 5.
void write_dataset(const fs::path& folder) {
  fs::create_directories(folder / "images");
  std::ofstream(folder / "dataset.json") << R"({"name": "tiny", "tolerance_px": 35})";
  std::ofstream csv(folder / "pairs.csv");
  csv << "map,view,shift_px,place,map_session,view_session\n";
  const std::vector<int> shifts = {-40, -10, 0, 25, 60};
  for (size_t i = 0; i < shifts.size(); ++i) {
    const auto pair = bearnav::synthetic_pair({480, 240}, shifts[i], 100 + i);
    const std::string map = "images/m" + std::to_string(i) + ".png";
    const std::string view = "images/v" + std::to_string(i) + ".png";
    cv::imwrite((folder / map).string(), pair.map);
    cv::imwrite((folder / view).string(), pair.view);
    const int stated = i + 1 == shifts.size() ? shifts[i] + 150 : shifts[i];
    csv << map << ',' << view << ',' << stated << ",p" << i % 2 << ",a,b\n";
  }
}

void write_text(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

const char* const kOrbBench = R"({
  // comments are allowed, as in every bearnav config
  "pipelines": [{"label": "orb", "config": {
    "feature": {"detector": {"name": "orb", "params": {"max_features": 500}}},
    "matching": {"ratio": 1.0, "cross_check": true}}}],
  "conditions": [{"label": "dark", "transforms": [{"type": "darken", "gain": 0.5}]}]
})";

std::string bench_command(const std::string& arguments) {
  return (bearnav::test::bin_dir() / "bearnav-bench").string() + " " + arguments;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The summary.csv fields of the row whose first three fields start with `prefix`.
std::vector<std::string> summary_row(const fs::path& out, const std::string& prefix) {
  std::istringstream lines(read_text(out / "summary.csv"));
  for (std::string line; std::getline(lines, line);)
    if (line.rfind(prefix, 0) == 0) {
      std::vector<std::string> fields;
      std::istringstream in(line);
      for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
      return fields;
    }
  return {};
}

// pairs.csv without the timing columns, which are the only part allowed to vary between runs.
std::string pairs_without_times(const fs::path& out) {
  std::istringstream lines(read_text(out / "pairs.csv"));
  std::string kept;
  for (std::string line; std::getline(lines, line);) {
    size_t cut = line.size();
    for (int column = 0; column < 4; ++column) cut = line.rfind(',', cut - 1);
    kept += line.substr(0, cut) + "\n";
  }
  return kept;
}

class BenchHarness : public ::testing::Test {
 protected:
  void SetUp() override {
    write_dataset(dir.path() / "tiny");
    write_text(dir.path() / "bench.json", kOrbBench);
  }
  // Runs the harness; returns its exit status and puts its output in `output`.
  int run(const std::string& arguments) {
    return bearnav::test::run_command(bench_command(arguments), &output);
  }
  // Expects a failure with exactly one line of output that contains every fragment.
  void expect_one_line_error(const std::string& arguments,
                             const std::vector<std::string>& fragments) {
    EXPECT_NE(run(arguments), 0) << output;
    std::string trimmed = output;
    while (!trimmed.empty() && trimmed.back() == '\n') trimmed.pop_back();
    EXPECT_EQ(trimmed.find('\n'), std::string::npos) << output;
    for (const auto& fragment : fragments)
      EXPECT_NE(output.find(fragment), std::string::npos) << "missing '" << fragment << "' in "
                                                          << output;
  }
  std::string data() const { return (dir.path() / "tiny").string(); }
  std::string config() const { return (dir.path() / "bench.json").string(); }

  bearnav::test::TempDir dir;
  std::string output;
};

TEST_F(BenchHarness, ReportsTheExpectedErrorRateAndAllOutputs) {
  const fs::path out = dir.path() / "out";
  ASSERT_EQ(run("--dataset " + data() + " --config " + config() + " --out " + out.string()), 0)
      << output;
  const auto recorded = summary_row(out, "orb,tiny,recorded,");
  ASSERT_GE(recorded.size(), 9u) << read_text(out / "summary.csv");
  EXPECT_EQ(recorded[4], "5");       // pairs
  EXPECT_EQ(recorded[5], "1");       // errors: only the pair with the false ground truth
  EXPECT_EQ(recorded[6], "20.00");   // error rate in percent
  EXPECT_EQ(recorded[8], "0.00");    // nothing inconclusive on these easy pairs
  // The darkened views are reported, and named as synthetic.
  EXPECT_FALSE(summary_row(out, "orb,tiny,synthetic dark,").empty());
  for (const char* file : {"pairs.csv", "summary.md", "breakdown.csv",
                           "error_rate_per_pipeline_and_dataset.png", "abs_error_cdf_tiny.png",
                           "abs_error_cdf_tiny_synthetic_dark.png"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  EXPECT_FALSE(cv::imread((out / "error_rate_per_pipeline_and_dataset.png").string()).empty());
  EXPECT_NE(read_text(out / "breakdown.csv").find("orb,tiny,recorded,place,p0,3,1,33.33"),
            std::string::npos)
      << read_text(out / "breakdown.csv");
}

TEST_F(BenchHarness, ResultsDoNotDependOnTheNumberOfThreads) {
  const fs::path one = dir.path() / "one", two = dir.path() / "two";
  const std::string common = "--dataset " + data() + " --config " + config();
  ASSERT_EQ(run(common + " --threads 1 --out " + one.string()), 0) << output;
  ASSERT_EQ(run(common + " --threads 2 --out " + two.string()), 0) << output;
  EXPECT_EQ(pairs_without_times(one), pairs_without_times(two));
  EXPECT_GT(pairs_without_times(one).size(), 200u);
}

TEST_F(BenchHarness, SweepMakesOnePipelinePerValue) {
  // The detector is named by a bare string; the sweep still reaches into its params.
  write_text(dir.path() / "bench.json", R"({"pipelines": [{"label": "orb",
    "config": {"feature": {"detector": "orb"}, "matching": {"ratio": 1.0, "cross_check": true}},
    "sweep": {"pointer": "/feature/detector/params/max_features", "values": [60, 300]}}]})");
  const fs::path out = dir.path() / "out";
  ASSERT_EQ(run("--dataset " + data() + " --config " + config() + " --out " + out.string()), 0)
      << output;
  const auto few = summary_row(out, "orb max_features=60,tiny,recorded,");
  const auto more = summary_row(out, "orb max_features=300,tiny,recorded,");
  ASSERT_GE(few.size(), 12u) << read_text(out / "summary.csv");
  ASSERT_GE(more.size(), 12u);
  EXPECT_LE(std::stod(few[11]), 60.0);  // features_per_image
  EXPECT_GT(std::stod(more[11]), 100.0);
  EXPECT_TRUE(fs::exists(out / "error_rate_vs_features_tiny.png"));
}

TEST_F(BenchHarness, MissingDatasetFolder) {
  expect_one_line_error("--dataset " + data() + "-absent --config " + config(),
                        {"tiny-absent", "not a folder"});
}

TEST_F(BenchHarness, PairsCsvWithoutShiftColumn) {
  write_text(dir.path() / "tiny" / "pairs.csv", "map,view\nimages/m0.png,images/v0.png\n");
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {"pairs.csv", "shift_px"});
}

TEST_F(BenchHarness, UnreadableImage) {
  write_text(dir.path() / "tiny" / "images" / "v3.png", "not an image");
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {"pairs.csv: line 5: column view", "v3.png"});
}

TEST_F(BenchHarness, UnknownPlugin) {
  std::string text = kOrbBench;
  text.replace(text.find("\"orb\", \"params\""), 5, "\"orbx\"");
  write_text(dir.path() / "bench.json", text);
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {"bench.json", "/pipelines/0/config", "/feature/detector/name", "orbx"});
}

TEST_F(BenchHarness, UnknownTransformAndKey) {
  std::string text = kOrbBench;
  text.replace(text.find("darken"), 6, "darkne");
  write_text(dir.path() / "bench.json", text);
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {"bench.json", "/conditions/0/transforms/0/type", "darken"});
  write_text(dir.path() / "bench.json", R"({"pipelines": [{"lable": "x"}]})");
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {"bench.json", "/pipelines/0/lable", "label"});
}

// summary.csv, or summary.md, without the last 3 columns of the summary (the timings): every line
// of the CSV, and the Markdown rows of the summary's 15 cells (16 bars; the tables by place have
// no timings and stay whole).
std::string summary_without_timing(const fs::path& file) {
  std::istringstream lines(read_text(file));
  const bool markdown = file.extension() == ".md";
  const char separator = markdown ? '|' : ',';
  std::string kept;
  for (std::string line; std::getline(lines, line);) {
    size_t cut = line.size();
    if (!markdown || std::count(line.begin(), line.end(), '|') == 16) {
      if (markdown) --cut;  // the closing bar
      for (int column = 0; column < 3; ++column) cut = line.rfind(separator, cut - 1);
    }
    kept += line.substr(0, cut) + "\n";
  }
  return kept;
}

// Every file a single run writes, compared with the merged one: PNGs and the breakdown byte for
// byte, the per-pair CSV, summary CSV and Markdown without their timing columns.
void expect_same_report(const fs::path& single, const fs::path& merged) {
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(single)) {
    const fs::path name = entry.path().filename();
    ++files;
    ASSERT_TRUE(fs::exists(merged / name)) << name;
    if (name == "pairs.csv") {
      EXPECT_EQ(pairs_without_times(single), pairs_without_times(merged));
    } else if (name == "summary.csv" || name == "summary.md") {
      EXPECT_EQ(summary_without_timing(single / name), summary_without_timing(merged / name))
          << name;
    } else {
      EXPECT_EQ(read_text(single / name), read_text(merged / name)) << name;
    }
  }
  EXPECT_GE(files, 6u);
}

// The tiny set with more pairs per image, so that shards must group pairs by image: every map
// image is also paired with the next view (a false ground truth, which only adds errors).
void add_shared_image_pairs(const fs::path& folder) {
  std::ofstream csv(folder / "pairs.csv", std::ios::app);
  for (int i = 0; i < 5; ++i)
    csv << "images/m" << i << ".png,images/v" << (i + 1) % 5 << ".png,0,p" << i % 2 << ",a,c\n";
  csv << "images/v2.png,images/m3.png,0,p1,b,a\n";
}

TEST_F(BenchHarness, MergedShardsEqualTheSingleRun) {
  add_shared_image_pairs(dir.path() / "tiny");
  const std::string common = "--dataset " + data() + " --config " + config();
  const fs::path single = dir.path() / "single", merged = dir.path() / "merged";
  ASSERT_EQ(run(common + " --threads 2 --out " + single.string()), 0) << output;
  std::string shards;
  for (int k = 3; k >= 1; --k) {  // any order
    const fs::path shard = dir.path() / ("shard" + std::to_string(k));
    ASSERT_EQ(run(common + " --threads 1 --shard " + std::to_string(k) + "/3 --out " +
                  shard.string()), 0) << output;
    EXPECT_TRUE(fs::exists(shard / "shard.json"));
    EXPECT_FALSE(fs::exists(shard / "pairs.csv"));  // a shard is not a report
    shards += " " + shard.string();
  }
  ASSERT_EQ(run("merge" + shards + " --out " + merged.string()), 0) << output;
  expect_same_report(single, merged);
  EXPECT_NE(read_text(merged / "pairs.csv").find("images/v2.png,images/m3.png"), std::string::npos);
}

TEST_F(BenchHarness, MergeNamesMissingDuplicatedAndMismatchedShards) {
  const std::string common = "--dataset " + data() + " --config " + config();
  const auto shard = [&](const std::string& name) { return (dir.path() / name).string(); };
  ASSERT_EQ(run(common + " --shard 1/3 --out " + shard("a1")), 0) << output;
  ASSERT_EQ(run(common + " --shard 2/3 --out " + shard("a2")), 0) << output;
  ASSERT_EQ(run(common + " --shard 3/3 --out " + shard("a3")), 0) << output;
  const std::string out = " --out " + shard("merged");
  expect_one_line_error("merge " + shard("a1") + " " + shard("a3") + out,
                        {"shard 2/3 is missing"});
  expect_one_line_error("merge " + shard("a1") + " " + shard("a2") + " " + shard("a2") + " " +
                            shard("a3") + out,
                        {shard("a2") + " and " + shard("a2") + " are both shard 2/3"});
  expect_one_line_error("merge " + shard("a1") + " " + shard("absent") + out,
                        {shard("absent"), "not a finished shard"});

  // A shard of another split, of another config, and of another dataset.
  ASSERT_EQ(run(common + " --shard 2/4 --out " + shard("b2")), 0) << output;
  expect_one_line_error("merge " + shard("a1") + " " + shard("b2") + " " + shard("a3") + out,
                        {shard("b2"), "shard 2/4", "1/3"});
  write_text(dir.path() / "other.json", std::string(kOrbBench).replace(
                                            std::string(kOrbBench).find("500"), 3, "400"));
  ASSERT_EQ(run("--dataset " + data() + " --config " + (dir.path() / "other.json").string() +
                " --shard 2/3 --out " + shard("c2")), 0) << output;
  expect_one_line_error("merge " + shard("a1") + " " + shard("c2") + " " + shard("a3") + out,
                        {shard("c2"), "another bench config", "other.json"});
  add_shared_image_pairs(dir.path() / "tiny");
  ASSERT_EQ(run(common + " --shard 2/3 --out " + shard("d2")), 0) << output;
  expect_one_line_error("merge " + shard("a1") + " " + shard("d2") + " " + shard("a3") + out,
                        {shard("d2"), "other datasets", "tiny", "pairs_csv"});
  // The complete set still merges.
  ASSERT_EQ(run("merge " + shard("a3") + " " + shard("a1") + " " + shard("a2") + out), 0)
      << output;

  // An image that both shards read (v0 is a view of the first and of the last map image) changed
  // between them.
  ASSERT_EQ(run(common + " --shard 1/2 --out " + shard("e1")), 0) << output;
  cv::imwrite((dir.path() / "tiny" / "images" / "v0.png").string(),
              bearnav::synthetic_pair({480, 240}, 0, 7).view);
  ASSERT_EQ(run(common + " --shard 2/2 --out " + shard("e2")), 0) << output;
  expect_one_line_error("merge " + shard("e1") + " " + shard("e2") + out,
                        {shard("e2"), "other datasets", "image images/v0.png has other pixels"});
}

TEST_F(BenchHarness, ShardAndSlurmArguments) {
  expect_one_line_error("--dataset " + data() + " --config " + config() + " --shard 4/3",
                        {"--shard", "4/3", "1 <= K <= N"});
  expect_one_line_error("--dataset " + data() + " --config " + config() + " --submit",
                        {"--submit", "--slurm"});
  expect_one_line_error("--dataset " + data() + " --config " + config() + " --slurm 9",
                        {"--slurm", "5 units of work"});
}

TEST_F(BenchHarness, SlurmJobsAreAnArrayAndAMergeAfterIt) {
  const fs::path out = dir.path() / "cluster";
  ASSERT_EQ(run("--dataset " + data() + " --config " + config() + " --slurm 3 --slurm-opts "
                "'--partition=short --time=0:10:00' --out " + out.string()), 0) << output;
  const std::string array = read_text(out / "slurm" / "bench.sbatch");
  for (const char* line : {"#SBATCH --array=1-3\n", "#SBATCH --partition=short\n",
                           "#SBATCH --time=0:10:00\n", "--shard \"${SLURM_ARRAY_TASK_ID}/3\"",
                           "--threads \"${SLURM_CPUS_PER_TASK:-1}\"", "slurm/logs/shard-%A_%a.out"})
    EXPECT_NE(array.find(line), std::string::npos) << line << " in\n" << array;
  const std::string merge = read_text(out / "slurm" / "merge.sbatch");
  EXPECT_NE(merge.find("#SBATCH --kill-on-invalid-dep=yes"), std::string::npos) << merge;
  EXPECT_NE(merge.find("shards/3-of-3' --out"), std::string::npos) << merge;
  EXPECT_NE(read_text(out / "slurm" / "submit.sh").find("--dependency=afterok:"),
            std::string::npos);

  // The plain command lines are the whole job: run them one after the other, as any engine would.
  std::istringstream commands(read_text(out / "commands.txt"));
  int lines = 0;
  for (std::string command; std::getline(commands, command); ++lines)
    ASSERT_EQ(bearnav::test::run_command(command, &output), 0) << command << "\n" << output;
  EXPECT_EQ(lines, 4);
  const fs::path single = dir.path() / "single";
  ASSERT_EQ(run("--dataset " + data() + " --config " + config() + " --out " + single.string()), 0);
  expect_same_report(single, out);
}

// A real set: the 66 pairs of michigan's first place, in the shared layout.
TEST_F(BenchHarness, MergedShardsEqualTheSingleRunOnRecordedData) {
  BEARNAV_REQUIRE_SHARED_DATA();
  const fs::path michigan = bearnav::test::shared_datasets_dir() / "michigan";
  const fs::path subset = dir.path() / "michigan-p01";
  fs::create_directories(subset);
  fs::copy_file(michigan / "dataset.json", subset / "dataset.json");
  fs::create_directory_symlink(michigan / "images", subset / "images");
  std::istringstream rows(read_text(michigan / "pairs.csv"));
  std::string csv, row;
  std::getline(rows, csv);
  csv += "\n";
  while (std::getline(rows, row))
    if (row.rfind("images/p01/", 0) == 0) csv += row + "\n";
  write_text(subset / "pairs.csv", csv);
  const std::string common = "--dataset " + subset.string() + " --config " + config();
  const fs::path single = dir.path() / "single", merged = dir.path() / "merged";
  ASSERT_EQ(run(common + " --out " + single.string()), 0) << output;
  std::string shards;
  for (int k = 1; k <= 4; ++k) {
    const fs::path shard = dir.path() / ("shard" + std::to_string(k));
    ASSERT_EQ(run(common + " --shard " + std::to_string(k) + "/4 --out " + shard.string()), 0)
        << output;
    shards += " " + shard.string();
  }
  ASSERT_EQ(run("merge" + shards + " --out " + merged.string()), 0) << output;
  expect_same_report(single, merged);
  EXPECT_NE(read_text(merged / "summary.csv").find("orb,michigan,recorded,35,66,"),
            std::string::npos) << read_text(merged / "summary.csv");
}

TEST_F(BenchHarness, MissingArguments) {
  expect_one_line_error("--config " + config(), {"--dataset"});
  expect_one_line_error("--dataset " + data(), {"--config"});
}


TEST_F(BenchHarness, DatasetJsonWithOverflowOrWrongType) {
  const std::string file = (dir.path() / "tiny" / "dataset.json").string();
  write_text(file, R"({"name": "tiny", "tolerance_px": 1e400})");
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {file + ": not valid JSON: number overflow parsing '1e400'"});
  write_text(file, R"({"name": 5, "tolerance_px": 35})");
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {file + ": /name: expected a string, got 5"});
  write_text(file, R"([{"name": "tiny"}])");
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {file + ": expected a JSON object"});
}

TEST_F(BenchHarness, DatasetJsonWithAByteOrderMarkIsRead) {
  // Windows editors save UTF-8 with a byte order mark; it is not part of the JSON.
  write_text(dir.path() / "tiny" / "dataset.json",
             "\xEF\xBB\xBF{\"name\": \"bom\", \"tolerance_px\": 35}");
  const fs::path out = dir.path() / "out-bom";
  ASSERT_EQ(run("--dataset " + data() + " --config " + config() + " --out " + out.string() +
                " --threads 1"),
            0)
      << output;
  EXPECT_NE(read_text(out / "summary.csv").find("bom"), std::string::npos);
}

TEST_F(BenchHarness, OnePixelHighImageIsRefusedAndLeavesNoOutputFolder) {
  // Both of one pair, so that their heights agree and only the size check can stop them.
  for (const char* name : {"tiny/images/m2.png", "tiny/images/v2.png"}) {
    const cv::Mat image = cv::imread((dir.path() / name).string());
    cv::imwrite((dir.path() / name).string(), image.rowRange(0, 1));
  }
  const fs::path out = dir.path() / "out-thin";
  expect_one_line_error("--dataset " + data() + " --config " + config() + " --out " + out.string(),
                        {"pairs.csv: line 4: column map", "m2.png: 480x1 pixels"});
  EXPECT_FALSE(fs::exists(out));
}

// bearnav train-descriptor (GRIEF) on the tiny set: STAR keypoints, BRIEF pairs evolved.
class TrainDescriptor : public BenchHarness {
 protected:
  // Trains for 2 generations into FOLDER/trained.json; returns the written pattern file's text.
  std::string train(const std::string& folder, const std::string& seed) {
    const fs::path out = dir.path() / folder / "trained.json";
    const std::string command = (bearnav::test::bin_dir() / "bearnav-train-descriptor").string() +
                                " --dataset " + data() + " --generations 2 --seed " + seed +
                                " --out " + out.string();
    EXPECT_EQ(bearnav::test::run_command(command, &output), 0) << output;
    EXPECT_FALSE(cv::imread((dir.path() / folder / "trained.png").string()).empty())
        << "no fitness plot";
    return read_text(out);
  }
  // A bench config of one pipeline: STAR + BRIEF with `pattern`.
  void write_pattern_bench(const std::string& pattern) {
    write_text(dir.path() / "bench.json",
               R"({"pipelines": [{"label": "star+brief", "config": {"feature": {"detector": "star",
               "descriptor": {"name": "brief", "params": {"pattern": ")" + pattern + R"("}}}}}]})");
  }
  int best_correct_pairs() const {
    const size_t best = output.find("best: generation");
    const size_t of = output.find(", ", best);
    EXPECT_NE(best, std::string::npos) << output;
    return std::stoi(output.substr(of + 2, output.find(" of ", of) - of - 2));
  }
};

TEST_F(TrainDescriptor, IsDeterministicForASeed) {
  const std::string first = train("first", "7");
  const std::string first_output = output;
  const std::string second = train("second", "7");
  EXPECT_EQ(first, second);
  // the plot shows every generation's score, so it is the same only if every generation was
  EXPECT_EQ(read_text(dir.path() / "first" / "trained.png"),
            read_text(dir.path() / "second" / "trained.png"));
  const auto pattern = bearnav::brief::parse_pattern(first, "first.json", 23);
  EXPECT_EQ(pattern.name, "trained");
  EXPECT_EQ(pattern.pairs.size(), 256u);
  EXPECT_EQ(pattern.seed, 7u);
  EXPECT_EQ(pattern.generations, 2);
  EXPECT_EQ(pattern.trained_on, std::vector<std::string>{"tiny"});
  // the same summary but for the folder names
  EXPECT_EQ(first_output.substr(0, first_output.find("written to")),
            output.substr(0, output.find("written to")));
}

TEST_F(TrainDescriptor, PatternFileRoundTripsThroughTheBriefPlugin) {
  train("three", "3");
  const int correct = best_correct_pairs();
  const fs::path file = dir.path() / "three" / "trained.json";
  // The bench, through the plugin, finds what the trainer scored.
  write_pattern_bench(file.string());
  const fs::path out = dir.path() / "out";
  ASSERT_EQ(run("--dataset " + data() + " --config " + config() + " --out " + out.string()), 0)
      << output;
  const auto row = summary_row(out, "star+brief,tiny,recorded,");
  ASSERT_GE(row.size(), 9u) << read_text(out / "summary.csv");
  EXPECT_EQ(std::stoi(row[5]), 5 - correct);

  // A map records the file by its name and content: the same at another path, not another pattern.
  const auto recorded = [&](const fs::path& pattern) {
    const auto config = bearnav::Config::from_json(
        {{"feature", {{"detector", "star"},
                      {"descriptor", {{"name", "brief"}, {"params", {{"pattern", pattern.string()}}}}}}}},
        "test");
    const auto& registry = bearnav::test::build_registry();
    const auto pipeline = bearnav::make_pipeline(config, registry);
    const bearnav::MapManifest manifest =
        bearnav::describe_map(config, registry, *pipeline, bearnav::CameraInfo{480, 240, 1.0}, {});
    return manifest.descriptor["params"]["pattern"];
  };
  const auto pattern = bearnav::brief::read_pattern_file(file, 23);
  const nlohmann::json expected = {{"name", "trained"},
                                   {"content_hash", bearnav::brief::pattern_hash(pattern.pairs)}};
  EXPECT_EQ(recorded(file), expected);
  fs::create_directories(dir.path() / "elsewhere");
  fs::copy_file(file, dir.path() / "elsewhere" / "trained.json");
  EXPECT_EQ(recorded(dir.path() / "elsewhere" / "trained.json"), expected);
  auto changed = pattern;
  std::swap(changed.pairs[0].x, changed.pairs[0].y);  // the first bit inverted
  write_text(dir.path() / "elsewhere" / "trained.json", bearnav::brief::pattern_json(changed));
  EXPECT_NE(recorded(dir.path() / "elsewhere" / "trained.json")["content_hash"],
            expected["content_hash"]);
}

TEST_F(TrainDescriptor, BadPatternFileIsOneLineNamingTheFileAndPair) {
  const fs::path file = dir.path() / "bad.json";
  std::string pairs;
  for (int i = 0; i < 256; ++i) pairs += std::string(i ? ", " : "") + (i == 3 ? "[1, 2, 30, 4]" : "[1, 2, 3, 4]");
  write_text(file, R"({"name": "bad", "bytes": 32, "trained_on": [], "seed": 1, "generations": 0,
                      "pairs": [)" + pairs + "]}");
  write_pattern_bench(file.string());
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {"bench.json", "/feature/descriptor/params/pattern", file.string() + ": /pairs/3",
                         "within +-23 px", "[1,2,30,4]"});
  write_text(file, R"({"name": "bad", "bytes": 32})");
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {"/feature/descriptor/params/pattern", "bad.json: /pairs: missing"});
  write_pattern_bench("grief-nonexistent");
  expect_one_line_error("--dataset " + data() + " --config " + config(),
                        {"/feature/descriptor/params/pattern", "expected \"default\", a shipped pattern",
                         "grief-nonexistent"});
}

}  // namespace
