#include <fstream>
#include <opencv2/imgcodecs.hpp>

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
                              "bench", "experiment", "frontend-timing", "robot-timing", "view"}) {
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

}  // namespace
}  // namespace bearnav
