#include <sys/stat.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "bearnav/synthetic.hpp"
#include "cli_outcome.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

using test::bearnav;
using test::expect_one_line_error;
using test::Outcome;

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const SyntheticPair pair = synthetic_pair({320, 240}, 12, 5);
    cv::imwrite((dir_.path() / "map.png").string(), pair.map);
    cv::imwrite((dir_.path() / "view.png").string(), pair.view);
    cv::imwrite((dir_.path() / "short.png").string(), pair.view.rowRange(0, 200));
    cv::imwrite((dir_.path() / "blank.png").string(), cv::Mat(240, 320, CV_8U, cv::Scalar(90)));
    std::ofstream(dir_.path() / "text.png") << "not an image";
  }
  std::string path(const std::string& name) const { return (dir_.path() / name).string(); }
  std::string config(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  test::TempDir dir_;
};

TEST_F(CliTest, AlignsTheBuiltInPairWithoutFiles) {
  const Outcome outcome = bearnav("align");
  ASSERT_EQ(outcome.status, 0) << outcome.output;
  EXPECT_NE(outcome.output.find("truth:     +37 px"), std::string::npos) << outcome.output;
  EXPECT_NE(outcome.output.find("shift:     +3"), std::string::npos) << outcome.output;
}

TEST_F(CliTest, AlignsTwoFilesAndDrawsThePicture) {
  const Outcome outcome = bearnav("align " + path("map.png") + " " + path("view.png") +
                                  " --viz " + path("viz.png"));
  ASSERT_EQ(outcome.status, 0) << outcome.output;
  EXPECT_NE(outcome.output.find("shift:     +1"), std::string::npos) << outcome.output;
  const cv::Mat picture = cv::imread(path("viz.png"));
  ASSERT_FALSE(picture.empty());
  EXPECT_EQ(picture.cols, 320);
  EXPECT_GT(picture.rows, 480);  // both images and the histogram under them
}

TEST_F(CliTest, EverySubcommandHasHelp) {
  const Outcome top = bearnav("--help");
  ASSERT_EQ(top.status, 0) << top.output;
  for (const char* command : {"align", "demo", "teach", "repeat", "bench", "experiment"})
    EXPECT_NE(top.output.find(std::string("\n  ") + command + " "), std::string::npos) << top.output;
  for (const char* command : {"align", "plugins", "features", "teach", "repeat", "map", "demo",
                              "bench", "train-descriptor", "experiment", "frontend-timing",
                              "robot-timing", "view"}) {
    const Outcome outcome = bearnav(std::string(command) + " --help");
    EXPECT_EQ(outcome.status, 0) << command;
    EXPECT_EQ(outcome.output.rfind("usage: bearnav " + std::string(command), 0), 0u) << outcome.output;
  }
}

TEST_F(CliTest, PluginsAreListedAndShown) {
  const Outcome list = bearnav("plugins");
  ASSERT_EQ(list.status, 0) << list.output;
  for (const char* name : {"orb", "agast", "brief", "histogram"})
    EXPECT_NE(list.output.find(std::string("\n") + name + " "), std::string::npos) << list.output;
  const Outcome show = bearnav("plugins show histogram");
  ASSERT_EQ(show.status, 0);
  EXPECT_NE(show.output.find("\"bin_width\": 20"), std::string::npos) << show.output;
  expect_one_line_error(bearnav("plugins show histogam"), "did you mean 'histogram'?");
}

TEST_F(CliTest, MissingConfig) {
  expect_one_line_error(bearnav("align --config " + path("none.json")),
                        path("none.json") + ": cannot read the config file");
}

TEST_F(CliTest, MalformedConfig) {
  expect_one_line_error(bearnav("align --config " + config("bad.json", "{\"voting\": ")),
                        path("bad.json") + ": not valid JSON");
}

TEST_F(CliTest, UnknownPluginName) {
  const std::string file = config("unknown.json", R"({"feature": {"detector": "orbb"}})");
  expect_one_line_error(bearnav("align --config " + file),
                        file + ": /feature/detector/name: no feature plugin named 'orbb' (did you "
                               "mean 'orb'?); installed: ");
}

TEST_F(CliTest, BadParameterValue) {
  const std::string file = config("range.json", R"({"voting": {"params": {"bin_width": -2}}})");
  expect_one_line_error(bearnav("align --config " + file),
                        file + ": /voting/params/bin_width: expected a number > 0, got -2");
}

TEST_F(CliTest, NonPluginFileOnThePluginPath) {
  std::filesystem::create_directories(path("plugins"));
  std::ofstream(path("plugins/bearnav_fake.so")) << "junk";
  const std::string file =
      config("fake.json", R"({"plugin_paths": ["plugins"], "voting": {"name": "fake"}})");
  expect_one_line_error(bearnav("align --config " + file), "bearnav_fake.so: cannot be loaded");
}

TEST_F(CliTest, MissingImage) {
  expect_one_line_error(bearnav("align " + path("nothere.png") + " " + path("view.png")),
                        path("nothere.png") + ": cannot read the image file (does it exist?)");
}

TEST_F(CliTest, FileThatIsNotAnImage) {
  expect_one_line_error(bearnav("align " + path("map.png") + " " + path("text.png")),
                        path("text.png") + ": not an image OpenCV can read");
}

TEST_F(CliTest, ImagesOfDifferentHeights) {
  expect_one_line_error(bearnav("align " + path("map.png") + " " + path("short.png")),
                        "the images differ in height (240 and 200 rows)");
}

TEST_F(CliTest, FeaturelessImagesAreInconclusiveNotANumber) {
  const Outcome outcome = bearnav("align " + path("blank.png") + " " + path("blank.png"));
  EXPECT_EQ(outcome.status, 0) << outcome.output;
  EXPECT_NE(outcome.output.find("shift:     inconclusive"), std::string::npos) << outcome.output;
}

TEST_F(CliTest, UnknownCommandAndOption) {
  expect_one_line_error(bearnav("algin"), "'algin' is not a bearnav command (did you mean 'align'?)");
  expect_one_line_error(bearnav("align --vis x.png"), "unknown option --vis");
}

TEST_F(CliTest, FeaturesAreWrittenAsOpenCvYaml) {
  const Outcome outcome = bearnav("features " + path("map.png") + " --out " + path("f.yml"));
  ASSERT_EQ(outcome.status, 0) << outcome.output;
  cv::FileStorage storage(path("f.yml"), cv::FileStorage::READ);
  ASSERT_TRUE(storage.isOpened());
  std::vector<cv::KeyPoint> keypoints;
  cv::read(storage["keypoints"], keypoints);
  cv::Mat descriptors;
  storage["descriptors"] >> descriptors;
  EXPECT_GT(keypoints.size(), 100u);
  EXPECT_EQ(descriptors.rows, static_cast<int>(keypoints.size()));
  EXPECT_EQ(descriptors.cols, 32);
}


int lines_containing(const std::string& text, const std::string& part) {
  std::istringstream in(text);
  int count = 0;
  for (std::string line; std::getline(in, line);) count += line.find(part) != std::string::npos;
  return count;
}

TEST_F(CliTest, AlignWithTheDefaultConfigLoadsOnlyThePluginsItNames) {
  std::string output;
  const int status =
      test::run_command("LD_DEBUG=libs " + (test::bin_dir() / "bearnav").string() + " align", &output);
  ASSERT_EQ(status, 0) << output;
  EXPECT_GT(lines_containing(output, "calling init: "), 0) << "LD_DEBUG printed nothing";
  EXPECT_GT(lines_containing(output, "bearnav_agast.so"), 0) << output;
  EXPECT_GT(lines_containing(output, "bearnav_brief.so"), 0) << output;
  EXPECT_GT(lines_containing(output, "bearnav_histogram.so"), 0) << output;
  EXPECT_EQ(lines_containing(output, "bearnav_orb.so"), 0) << output;
  // Cyclone DDS is the ros2 plugin's dependency; the simulator is not named either.
  EXPECT_EQ(lines_containing(output, "libddsc"), 0);
  EXPECT_EQ(lines_containing(output, "bearnav_ros2.so"), 0);
  EXPECT_EQ(lines_containing(output, "bearnav_sim.so"), 0);
}

TEST_F(CliTest, APluginThatCrashesWhileLoadingBreaksOnlyConfigsNamingIt) {
  std::filesystem::create_directories(path("plugins"));
  std::filesystem::copy_file(std::string(BEARNAV_FIXTURE_PLUGIN_DIR) + "/bearnav_crash_at_load.so",
                             path("plugins/bearnav_crash_at_load.so"));
  ASSERT_EQ(::mkfifo(path("plugins/bearnav_fifo.so").c_str(), 0600), 0);
  const std::string file = config("crash.json", R"({"plugin_paths": ["plugins"]})");
  const Outcome list = bearnav("plugins --config " + file);
  EXPECT_EQ(list.status, 0) << list.output;
  EXPECT_NE(list.output.find("\nhistogram "), std::string::npos) << list.output;
  EXPECT_NE(list.output.find("skipped " + path("plugins/bearnav_crash_at_load.so") +
                             ": crashed while being loaded (signal 11, Segmentation fault)"),
            std::string::npos)
      << list.output;
  EXPECT_NE(list.output.find("skipped " + path("plugins/bearnav_fifo.so") +
                             ": not a regular file; a plugin is a shared object (.so), this is a "
                             "FIFO, never opened"),
            std::string::npos)
      << list.output;
  EXPECT_EQ(bearnav("align --config " + file).status, 0);
  const std::string naming = config(
      "naming.json", R"({"plugin_paths": ["plugins"], "voting": {"name": "crash_at_load"}})");
  expect_one_line_error(bearnav("align --config " + naming),
                        naming + ": /voting/name: plugin 'crash_at_load': " +
                            path("plugins/bearnav_crash_at_load.so") + ": crashed while being loaded");
}

TEST_F(CliTest, APluginFoundTwiceIsReportedAndWarnedAboutWhenUsed) {
  std::filesystem::create_directories(path("plugins"));
  const std::filesystem::path shipped = BEARNAV_TEST_PLUGIN_DIR;
  for (const char* file : {"bearnav_histogram.so", "bearnav_histogram.json"})
    std::filesystem::copy_file(shipped / file, path("plugins") + "/" + file);
  const std::string file = config("twice.json", R"({"plugin_paths": ["plugins"]})");
  const Outcome list = bearnav("plugins --config " + file);
  EXPECT_EQ(list.status, 0) << list.output;
  EXPECT_NE(list.output.find("duplicate: plugin 'histogram' is also " +
                             (shipped / "bearnav_histogram.so").string() + ", which is never used"),
            std::string::npos)
      << list.output;
  const Outcome align = bearnav("align --config " + file);
  EXPECT_EQ(align.status, 0) << align.output;
  EXPECT_NE(align.output.find("bearnav: warning: plugin 'histogram' is found more than once on the "
                              "search path; using " + path("plugins/bearnav_histogram.so")),
            std::string::npos)
      << align.output;
}

TEST_F(CliTest, AFactoryThrowingANonStandardExceptionIsOneLine) {
  const std::string file = config("foreign.json", std::string(R"({"plugin_paths": [")") +
                                                      BEARNAV_FIXTURE_PLUGIN_DIR +
                                                      R"("], "robot": "foreign_exception"})");
  expect_one_line_error(bearnav("teach --config " + file + " --map " + path("map")),
                        file + ": /robot/name: plugin 'foreign_exception' failed to start: its "
                               "factory threw an exception that is not a std::exception");
}

}  // namespace
}  // namespace bearnav
