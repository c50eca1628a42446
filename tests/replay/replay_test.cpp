#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "bearnav/bearnav2.hpp"
#include "bearnav/engine.hpp"
#include "bearnav/error.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/synthetic.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;

// The replay backend shows the recorded image of the distance reached, shifted by the heading
// error: a robot there is never beside the route, so steering toward it by a sideways offset
// (lateral_lookahead) only turns it off the route's heading.
Config replay_config(const std::string& route, double offset, double hfov_deg) {
  return Config::from_json(
      {{"feature", {{"detector", "orb"}}},
       {"map", {{"fsync", false}, {"thumbnail_width", 320}}},
       {"repeat", {{"lateral_lookahead", 0.0}}},
       {"robot",
        {{"name", "replay"},
         {"params", {{"route", route}, {"start_heading_offset", offset}, {"hfov_deg", hfov_deg},
                     {"loop", false}}}}}},
      "replay test config");
}

// A straight 6 m route of textured 320x240 images every metre, kept at full width.
void write_straight_route(const fs::path& dir, const Config& config) {
  const PluginRegistry& registry = test::build_registry();
  const auto pipeline = make_pipeline(config, registry);
  TeachSettings settings = teach_settings(config);
  settings.map_spacing = 1.0;
  MapManifest manifest =
      describe_map(config, registry, *pipeline, CameraInfo{320, 240, 60 * M_PI / 180}, settings);
  MapWriter writer(dir, manifest, settings.write);
  writer.add_profile_entry({0.0, 0.5, 0.0});
  for (int place = 0; place <= 6; ++place) {
    const cv::Mat image = synthetic_pair(cv::Size(320, 240), 0, 100 + place).map;
    LocalMap local;
    local.distance = place;
    local.features = pipeline->extract(image);
    local.thumbnail = image;
    writer.add_local_map(local);
  }
  writer.finish(6.0);
}

TEST(Replay, ConvergesFromAHeadingOffsetOnAStraightRoute) {
  test::TempDir dir;
  const fs::path route = dir.path() / "route";
  write_straight_route(route, replay_config("unused", 0, 0));
  const Config config = replay_config(route.string(), 0.1, 0);
  const Map map = Map::load(route);
  const RepeatResult result =
      repeat_from_config(config, test::build_registry(), map, repeat_settings(config));
  ASSERT_EQ(result.loops.size(), 1u);
  ASSERT_TRUE(result.loops[0].ground_truth);
  EXPECT_LT(std::abs(result.loops[0].ground_truth->theta), 0.02);
  EXPECT_NEAR(result.loops[0].ground_truth->x, 6.0, 0.2);
}

TEST(Replay, ProfileAloneKeepsTheOffset) {
  test::TempDir dir;
  const fs::path route = dir.path() / "route";
  write_straight_route(route, replay_config("unused", 0, 0));
  const Config config = replay_config(route.string(), 0.1, 0);
  RepeatSettings settings = repeat_settings(config);
  settings.mode = RepeatMode::ProfileOnly;
  const RepeatResult result =
      repeat_from_config(config, test::build_registry(), Map::load(route), settings);
  ASSERT_TRUE(result.loops.at(0).ground_truth);
  EXPECT_NEAR(result.loops[0].ground_truth->theta, 0.1, 1e-9);
}

TEST(Replay, RefusesMapsWithoutFullImages) {
  test::TempDir dir;
  const fs::path route = dir.path() / "route";
  const Config small = Config::from_json(
      {{"feature", {{"detector", "orb"}}}, {"map", {{"fsync", false}, {"thumbnail_width", 64}}}},
      "small thumbnails");
  TeachSettings settings = teach_settings(small);
  const auto pipeline = make_pipeline(small, test::build_registry());
  MapWriter writer(route, describe_map(small, test::build_registry(), *pipeline,
                                       CameraInfo{320, 240, 1.0}, settings),
                   settings.write);
  writer.add_profile_entry({0.0, 0.5, 0.0});
  LocalMap local;
  const cv::Mat image = synthetic_pair(cv::Size(320, 240), 0, 1).map;
  local.features = pipeline->extract(image);
  local.thumbnail = make_thumbnail(image, 64);
  writer.add_local_map(local);
  writer.finish(1.0);
  const Config config = replay_config(route.string(), 0.0, 0);
  try {
    make_robot(config, test::build_registry());
    FAIL() << "replayed 64 px thumbnails as camera images";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("thumbnail_width 320"), std::string::npos) << e.what();
  }
}

// The figure: the imported spot-courtyard route repeated on its own images from a
// 0.1 rad heading offset; one loop here (the report gives three).
TEST(Replay, SpotCourtyardConvergesFromATenthOfARadian) {
  BEARNAV_REQUIRE_SHARED_DATA();
  test::TempDir dir;
  const fs::path folder = test::shared_datasets_dir() / "spot-courtyard" / "bearnav2-map";
  Config config = replay_config(folder.string(), 0.1, 70.0);
  import_bearnav2_map(folder, dir.path() / "map", config, test::build_registry(), 70.0);
  RepeatSettings settings = repeat_settings(config);
  const RepeatResult result =
      repeat_from_config(config, test::build_registry(), Map::load(dir.path() / "map"), settings);
  ASSERT_EQ(result.loops.size(), 1u);
  ASSERT_TRUE(result.loops[0].ground_truth);
  std::cout << "spot-courtyard replay from 0.1 rad: heading error at the loop end "
            << result.loops[0].ground_truth->theta << " rad\n";
  EXPECT_LT(std::abs(result.loops[0].ground_truth->theta), 0.02);
}

}  // namespace
}  // namespace bearnav
