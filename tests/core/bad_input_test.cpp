// Hostile and broken input, as fuzzing and users found it: every case is one line naming the file,
// a non-zero exit, no crash, no hang and nothing half-written left behind.
#include <sys/stat.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "bearnav/synthetic.hpp"
#include "cli_outcome.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace bearnav {
namespace {

using test::bearnav;
using test::expect_one_line_error;
using test::Outcome;

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    const SyntheticPair pair = synthetic_pair({320, 240}, 12, 5);
    cv::imwrite(path("map.png"), pair.map);
    cv::imwrite(path("view.png"), pair.view);
    map_ = dir_.path() / "map";
    fs::copy(test::source_dir() / "maps" / "examples" / "oval-orb", map_);
  }
  std::string path(const std::string& name) const { return (dir_.path() / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  std::string fifo(const std::string& name) const {
    ::mkfifo(path(name).c_str(), 0644);
    return path(name);
  }
  nlohmann::json manifest() const { return nlohmann::json::parse(read_text(map_ / "manifest.json")); }
  void write_manifest(const std::string& text) const {
    std::ofstream(map_ / "manifest.json") << text;
  }
  Outcome map_info() const { return bearnav("map info " + map_.string()); }
  std::string manifest_file() const { return (map_ / "manifest.json").string(); }

  test::TempDir dir_;
  fs::path map_;
};

TEST_F(BadInput, NumberOverflowInAConfig) {
  const std::string file = write("big.json", R"({"matching": {"ratio": 1e400}})");
  expect_one_line_error(bearnav("align --config " + file),
                        file + ": not valid JSON: number overflow parsing '1e400'");
}

TEST_F(BadInput, DeeplyNestedConfig) {
  const std::string file =
      write("deep.json", "{\"voting\": " + std::string(1000000, '[') + std::string(1000000, ']') +
                             "}");
  expect_one_line_error(bearnav("align --config " + file),
                        file + ": not valid JSON: nested deeper than 64 levels");
}

TEST_F(BadInput, NumberOverflowInAManifest) {
  nlohmann::json m = manifest();
  m["map_spacing"] = "HUGE";
  std::string text = m.dump();
  text.replace(text.find("\"HUGE\""), 6, "1e400");
  write_manifest(text);
  expect_one_line_error(map_info(), manifest_file() + ": not valid JSON: number overflow");
}

TEST_F(BadInput, DeeplyNestedManifest) {
  nlohmann::json m = manifest();
  m["robot"] = "DEEP";
  std::string text = m.dump();
  text.replace(text.find("\"DEEP\""), 6, std::string(1000000, '[') + std::string(1000000, ']'));
  write_manifest(text);
  expect_one_line_error(map_info(), manifest_file() + ": not valid JSON: nested deeper than 64");
}

TEST_F(BadInput, ManifestCountsMoreRecordsThanItsBytesHold) {
  nlohmann::json m = manifest();
  m["files"]["local_maps.bin"]["records"] = 3000000000ull;
  write_manifest(m.dump());
  expect_one_line_error(map_info(), "local_maps.bin: manifest.json /files/local_maps.bin/records "
                                    "commits 3000000000 records, but 48388 committed bytes hold "
                                    "at most 6046");
}

TEST_F(BadInput, ManifestCameraWidthOutOfRange) {
  nlohmann::json m = manifest();
  m["camera"]["width"] = std::uint64_t(1) << 40;
  write_manifest(m.dump());
  expect_one_line_error(map_info(), manifest_file() +
                                        ": /camera/width: expected an integer in [0, 32768], got "
                                        "1099511627776");
}

TEST_F(BadInput, FifoOrFolderInPlaceOfMapFiles) {
  fs::remove(map_ / "manifest.json");
  ::mkfifo((map_ / "manifest.json").c_str(), 0644);
  expect_one_line_error(map_info(), manifest_file() +
                                        ": cannot read the map manifest: it is a FIFO, not a "
                                        "regular file");
  fs::remove(map_ / "manifest.json");
  fs::create_directory(map_ / "manifest.json");
  expect_one_line_error(map_info(), manifest_file() +
                                        ": cannot read the map manifest: it is a folder, not a "
                                        "regular file");
  fs::remove(map_ / "manifest.json");
  fs::copy(test::source_dir() / "maps/examples/oval-orb/manifest.json", map_ / "manifest.json");
  fs::remove(map_ / "profile.bin");
  ::mkfifo((map_ / "profile.bin").c_str(), 0644);
  expect_one_line_error(map_info(), (map_ / "profile.bin").string() +
                                        ": not a regular file; expected the map's profile.bin");
}

TEST_F(BadInput, FifoInPlaceOfAConfigOrAnImage) {
  const std::string config = fifo("fifo.json");
  expect_one_line_error(bearnav("align --config " + config),
                        config + ": cannot read the config file: it is a FIFO, not a regular file");
  const std::string image = fifo("fifo.png");
  expect_one_line_error(bearnav("align " + path("map.png") + " " + image),
                        image + ": cannot read the image file: it is a FIFO, not a regular file");
}

TEST_F(BadInput, FifoOrFolderInPlaceOfAPlugin) {
  fs::create_directories(path("plugins"));
  fifo("plugins/bearnav_fifo.so");
  fs::create_directories(path("plugins/bearnav_folder.so"));
  const std::string file = write(
      "fifo-plugin.json", R"({"plugin_paths": ["plugins"], "voting": {"name": "fifo"}})");
  expect_one_line_error(bearnav("align --config " + file),
                        "plugin 'fifo': " + path("plugins/bearnav_fifo.so") +
                            ": not a regular file; a plugin is a shared object (.so)");
  const std::string folder = write(
      "folder-plugin.json", R"({"plugin_paths": ["plugins"], "voting": {"name": "folder"}})");
  expect_one_line_error(bearnav("align --config " + folder),
                        "plugin 'folder': " + path("plugins/bearnav_folder.so") +
                            ": not a regular file");
}

TEST_F(BadInput, ImagesTooThinOrTooLarge) {
  const cv::Mat map = cv::imread(path("map.png"), cv::IMREAD_GRAYSCALE);
  cv::imwrite(path("row.png"), map.rowRange(0, 1));
  cv::imwrite(path("column.png"), map.colRange(0, 1));
  expect_one_line_error(bearnav("align " + path("row.png") + " " + path("view.png")),
                        path("row.png") + ": 320x1 pixels; expected at least 8 in each direction");
  expect_one_line_error(bearnav("align " + path("map.png") + " " + path("column.png")),
                        path("column.png") + ": 1x240 pixels; expected at least 8 in each "
                                             "direction");
  // A header promising 40000 x 40000 pixels: OpenCV refuses it by assertion.
  const std::string huge = write("huge.pgm", "P5\n40000 40000\n255\n" + std::string(64, 'x'));
  expect_one_line_error(bearnav("align " + path("map.png") + " " + huge),
                        huge + ": larger than OpenCV's limit of 2^30 pixels");
}

TEST_F(BadInput, HistogramBinsTooFine) {
  const std::string file = write("fine.json", R"({"voting": {"params": {"bin_width": 1e-6}}})");
  expect_one_line_error(bearnav("align --config " + file),
                        file + ": /voting/params/bin_width: expected a number >= 0.1, got 1e-06");
}

TEST_F(BadInput, FeaturesIntoAFolderLeavesNoTemporaryFile) {
  fs::create_directories(path("out/features.yml"));
  expect_one_line_error(bearnav("features " + path("map.png") + " --out " +
                                path("out/features.yml")),
                        path("out/features.yml") + ": cannot write: Is a directory");
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(path("out")))
    left.push_back(entry.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"features.yml"});
}

TEST_F(BadInput, RefusedRepeatLeavesNoTelemetryFile) {
  // The example map was taught with ORB; a repeat configured with AGAST+BRIEF is refused.
  const std::string config =
      write("agast.json", R"({"feature": {"detector": "agast", "descriptor": "brief"},
                              "robot": {"name": "sim", "params": {}}})");
  expect_one_line_error(bearnav("repeat --config " + config + " --map " + map_.string() +
                                " --telemetry " + path("telemetry.csv")),
                        map_.string() + ": the map was taught with frontend \"orb\"");
  EXPECT_FALSE(fs::exists(path("telemetry.csv")));
}

}  // namespace
}  // namespace bearnav
