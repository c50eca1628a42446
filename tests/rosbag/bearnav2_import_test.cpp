#include <gtest/gtest.h>

#include <cmath>

#include "bearnav/bearnav2.hpp"
#include "bearnav/error.hpp"
#include "bearnav/pipeline.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;

fs::path spot_route() { return test::shared_datasets_dir() / "spot-courtyard" / "bearnav2-map"; }

TEST(Bearnav2Import, ReadsTheSpotCourtyardRoute) {
  BEARNAV_REQUIRE_SHARED_DATA();
  const Bearnav2Route route = read_bearnav2_route(spot_route());
  ASSERT_EQ(route.images.size(), 77u);
  EXPECT_NEAR(route.images.front().distance, 0.0, 1e-4);
  EXPECT_NEAR(route.length(), 73.49, 0.005);
  EXPECT_EQ(route.bag_records, 2398u);
  ASSERT_TRUE(route.step_size.has_value());
  EXPECT_EQ(*route.step_size, 1.0);
  ASSERT_GE(route.profile.size(), 2u);
  EXPECT_NEAR(route.bag_end_distance, 72.75, 0.005);
  // The teacher stopped the robot at the end; the import keeps the last moving command in force
  // up to the last image.
  EXPECT_LE(route.profile.back().distance, route.bag_end_distance);
  EXPECT_GT(route.profile.back().linear, 0.0);
  for (std::size_t i = 1; i < route.profile.size(); ++i) {
    EXPECT_LT(route.profile[i - 1].distance, route.profile[i].distance);
    EXPECT_TRUE(route.profile[i - 1].linear != route.profile[i].linear ||
                route.profile[i - 1].angular != route.profile[i].angular);
  }
}

TEST(Bearnav2Import, MakesAMapThatLoads) {
  BEARNAV_REQUIRE_SHARED_DATA();
  test::TempDir dir;
  const Config config = Config::from_json(
      {{"feature", {{"detector", "orb"}}}, {"map", {{"fsync", false}}}}, "test config");
  const Bearnav2Import result =
      import_bearnav2_map(spot_route(), dir.path() / "map", config, test::build_registry(), 70.0);
  const Map map = Map::load(dir.path() / "map");
  EXPECT_TRUE(map.manifest().complete);
  EXPECT_NEAR(map.length(), 73.49, 0.005);
  EXPECT_EQ(map.local_maps().size(), 77u);
  EXPECT_EQ(map.profile().size(), result.profile_entries);
  EXPECT_EQ(map.manifest().camera.width, 640);
  EXPECT_EQ(map.manifest().camera.height, 480);
  EXPECT_NEAR(map.manifest().camera.horizontal_fov_rad, 70.0 * M_PI / 180.0, 1e-9);
  EXPECT_EQ(map.manifest().map_spacing, 1.0);
  EXPECT_EQ(map.manifest().robot.value("name", ""), "bearnav2-import");
  for (const LocalMap& local : map.local_maps()) EXPECT_GT(local.features.keypoints.size(), 50u);
  // The route is a closed loop: the profile integrated over distance turns about once around.
  const Pose2D end = map.local_maps().back().odometry_pose;
  EXPECT_LT(std::hypot(end.x, end.y), 0.3 * map.length());
}

TEST(Bearnav2Import, NeedsTheFieldOfView) {
  BEARNAV_REQUIRE_SHARED_DATA();
  test::TempDir dir;
  try {
    import_bearnav2_map(spot_route(), dir.path() / "map", Config::builtin_default(),
                        test::build_registry(), std::nullopt);
    FAIL() << "imported without a field of view";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("hfov_deg"), std::string::npos) << e.what();
  }
}

TEST(Bearnav2Import, RefusesAFolderWithoutImages) {
  test::TempDir dir;
  EXPECT_THROW(read_bearnav2_route(dir.path()), Error);
  EXPECT_THROW(read_bearnav2_route(dir.path() / "absent"), Error);
}

}  // namespace
}  // namespace bearnav

namespace bearnav {
namespace {

TEST(Bearnav2Import, CommandLineImportThenInfo) {
  BEARNAV_REQUIRE_SHARED_DATA();
  test::TempDir dir;
  const std::string bearnav = (test::bin_dir() / "bearnav").string();
  const std::string out = (dir.path() / "map").string();
  std::string output;
  ASSERT_EQ(test::run_command(bearnav + " map import bearnav2 " + spot_route().string() +
                                  " --out " + out + " --hfov-deg 70",
                              &output),
            0)
      << output;
  EXPECT_NE(output.find("77 local maps"), std::string::npos) << output;
  ASSERT_EQ(test::run_command(bearnav + " map info " + out, &output), 0) << output;
  EXPECT_NE(output.find("path length:  73.49 m"), std::string::npos) << output;
  EXPECT_NE(output.find("70.0 deg"), std::string::npos) << output;
  EXPECT_NE(test::run_command(bearnav + " map import bearnav2 " + spot_route().string() +
                                  " --out " + (dir.path() / "other").string(),
                              &output),
            0);
  EXPECT_NE(output.find("--hfov-deg"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(dir.path() / "other"));
}

}  // namespace
}  // namespace bearnav
