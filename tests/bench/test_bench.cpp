#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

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

}  // namespace
