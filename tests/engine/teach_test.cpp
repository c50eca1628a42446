#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include "bearnav/engine.hpp"
#include "fake_robot.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;

std::shared_ptr<FeaturePipeline> orb_pipeline() {
  return make_pipeline(Config::from_json({{"feature", {{"detector", "orb"}}}}, "test config"),
                       test::build_registry());
}

MapWriter new_writer(const fs::path& dir, const FeaturePipeline& pipeline, RobotBackend& robot,
                     bool fsync = false) {
  TeachSettings settings;
  MapManifest manifest = describe_map(Config::builtin_default(), test::build_registry(), pipeline, robot, settings);
  return MapWriter(dir, manifest, {fsync});
}

const std::vector<test::FakeRobot::Segment> kLine = {{0.2, 0.0, 1.0}, {0.2, 0.5, 0.6}};

TEST(Teach, RecordsEachVelocityChangeAndALocalMapEverySpacing) {
  test::TempDir temp;
  test::FakeRobot robot(kLine);
  const auto pipeline = orb_pipeline();
  TeachResult result;
  {
    MapWriter writer = new_writer(temp.path() / "map", *pipeline, robot);
    result = teach(robot, *pipeline, writer, TeachSettings{});
  }
  EXPECT_FALSE(result.interrupted);
  EXPECT_NEAR(result.path_length, 1.6, 0.03);
  const Map map = Map::load(temp.path() / "map");
  EXPECT_TRUE(map.manifest().complete);
  EXPECT_EQ(map.manifest().frontend, "orb");
  EXPECT_EQ(map.manifest().camera.width, test::FakeRobot::kWidth);
  ASSERT_EQ(map.profile().size(), 2u);
  EXPECT_NEAR(map.profile()[1].distance, 1.0, 0.021);
  EXPECT_EQ(map.profile()[1].angular, 0.5);
  ASSERT_GE(map.local_maps().size(), 8u);
  EXPECT_EQ(map.local_maps().front().distance, 0.0);
  for (std::size_t i = 1; i < map.local_maps().size(); ++i) {
    const double gap = map.local_maps()[i].distance - map.local_maps()[i - 1].distance;
    EXPECT_GT(gap, 0.19);
    EXPECT_LT(gap, 0.23);
  }
  EXPECT_GT(map.local_maps()[3].features.keypoints.size(), 100u);
  EXPECT_TRUE(map.local_maps()[3].ground_truth.has_value());
  EXPECT_EQ(map.local_maps()[3].thumbnail.cols, 64);
  EXPECT_EQ(robot.last_command().linear, 0.0) << "the robot is stopped at the end";
}

// Where a repeat's loops end the visual localiser needs a local map ahead of the view as well as
// behind it; one a step after the last adds nothing; the paper's teach records none.
TEST(Teach, RecordsALocalMapWhereTheOperatorEndsThePath) {
  const auto pipeline = orb_pipeline();
  const auto teach_line = [&](double length, bool local_map_at_end = true) {
    test::TempDir temp;
    test::FakeRobot robot({{0.2, 0.0, length}});
    {
      MapWriter writer = new_writer(temp.path() / "map", *pipeline, robot);
      TeachSettings settings;
      settings.local_map_at_end = local_map_at_end;
      teach(robot, *pipeline, writer, settings);
    }
    const Map map = Map::load(temp.path() / "map");
    std::vector<double> distances;
    for (const LocalMap& local : map.local_maps()) distances.push_back(local.distance);
    return distances;
  };
  const std::vector<double> ends_between = teach_line(1.1);
  ASSERT_EQ(ends_between.size(), 7u);
  EXPECT_NEAR(ends_between[5], 1.0, 0.021);
  EXPECT_NEAR(ends_between[6], 1.1, 0.021);
  const std::vector<double> ends_just_after = teach_line(1.02);
  ASSERT_EQ(ends_just_after.size(), 6u);
  EXPECT_NEAR(ends_just_after.back(), 1.0, 0.021);
  const std::vector<double> the_papers = teach_line(1.1, /*local_map_at_end=*/false);
  ASSERT_EQ(the_papers.size(), 6u);
  EXPECT_NEAR(the_papers.back(), 1.0, 0.021);
}

TEST(Teach, StopFlagEndsTheTeachAndKeepsThePathSoFar) {
  test::TempDir temp;
  test::FakeRobot robot(kLine);
  std::atomic<bool> stop{false};
  robot.after_step = [&](int step) { if (step == 30) stop = true; };  // at 0.6 m
  const auto pipeline = orb_pipeline();
  MapWriter writer = new_writer(temp.path() / "map", *pipeline, robot);
  RunHooks hooks;
  hooks.stop = &stop;
  const TeachResult result = teach(robot, *pipeline, writer, TeachSettings{}, hooks);
  EXPECT_TRUE(result.interrupted);
  const Map map = Map::load(temp.path() / "map");
  EXPECT_NEAR(map.length(), 0.6, 0.021);
  EXPECT_EQ(map.local_maps().size(), 3u);  // at 0, 0.2 and 0.4 m; 0.6 m was not reached in time
}

TEST(Teach, KilledTeachLeavesTheLastCommittedMap) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  const auto pipeline = orb_pipeline();
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      test::FakeRobot robot(kLine);
      robot.after_step = [](int step) { if (step == 43) ::raise(SIGKILL); };  // at 0.86 m
      MapWriter writer = new_writer(dir, *pipeline, robot, /*fsync=*/true);
      teach(robot, *pipeline, writer, TeachSettings{});
    } catch (...) {
    }
    ::_exit(3);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the teach should have been killed";
  const Map map = Map::load(dir);
  EXPECT_FALSE(map.manifest().complete);
  EXPECT_EQ(map.local_maps().size(), 5u);
  EXPECT_NEAR(map.length(), 0.8, 0.021);
  EXPECT_EQ(map.profile().size(), 1u);
}

class RobotWithoutOperator : public test::FakeRobot {
 public:
  RobotWithoutOperator() : FakeRobot(kLine) {}
  std::optional<OperatorCommand> operator_command() override { return std::nullopt; }
};

TEST(Teach, NeedsAnOperator) {
  test::TempDir temp;
  RobotWithoutOperator robot;
  const auto pipeline = orb_pipeline();
  MapWriter writer = new_writer(temp.path() / "map", *pipeline, robot);
  EXPECT_THROW(teach(robot, *pipeline, writer, TeachSettings{}), Error);
}

}  // namespace
}  // namespace bearnav
