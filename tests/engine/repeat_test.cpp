#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <optional>

#include "bearnav/engine.hpp"
#include "bearnav/learned_map.hpp"
#include "fake_robot.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;

const std::vector<test::FakeRobot::Segment> kStraight = {{0.2, 0.0, 2.0}};

// A map of the fake robot's path (straight unless given), taught with the config's frontend.
Map teach_path(const fs::path& dir, const Config& config,
               const std::vector<test::FakeRobot::Segment>& path = kStraight) {
  test::FakeRobot robot(path);
  const auto pipeline = make_pipeline(config, test::build_registry());
  TeachSettings settings;
  settings.write.fsync = false;
  {
    MapWriter writer(dir, describe_map(config, test::build_registry(), *pipeline, robot, settings), settings.write);
    teach(robot, *pipeline, writer, settings);
  }
  return Map::load(dir);
}

struct RepeatRun {
  RepeatResult result;
  std::vector<TelemetryRecord> steps;
  Pose2D end;
};

RepeatRun repeat_from(const Map& map, const Pose2D& start, RepeatMode mode, int traversals = 1) {
  test::FakeRobot robot(kStraight, start);
  const Aligner aligner = make_aligner(Config::builtin_default(), test::build_registry());
  RepeatSettings settings;
  settings.mode = mode;
  settings.traversals = traversals;
  RepeatRun run;
  RunHooks hooks;
  hooks.on_step = [&](const StepSnapshot& step) { run.steps.push_back(*step.record); };
  run.result = repeat(robot, aligner, map, settings, hooks);
  run.end = *robot.ground_truth();
  return run;
}

TEST(Repeat, VisionTurnsARobotThatIsTurnedLeftBackToTheRight) {
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "map", Config::builtin_default());
  const RepeatRun run = repeat_from(map, {0.0, 0.0, 0.15}, RepeatMode::ProfileAndVision);
  ASSERT_FALSE(run.steps.empty());
  const TelemetryRecord& first = run.steps.front();
  ASSERT_TRUE(first.conclusive);
  // 0.15 rad to the left shows the scene 0.15 * 320 / 0.8 = 60 px to the right.
  EXPECT_NEAR(first.shift_px, 60.0, 4.0);
  EXPECT_NEAR(first.bearing_rad, -0.15, 0.01);
  EXPECT_LT(first.correction, 0.0);
  EXPECT_NEAR(run.end.theta, 0.0, 0.02);
}

// Learned features are a second experience: a vote the taught features leave inconclusive is
// taken again against all of them. Here every local map's taught features are made unmatchable
// (their descriptors inverted) and its real ones are recorded as learned, so the robot turned
// left can only be turned back by the second vote.
TEST(Repeat, AVoteTheTaughtFeaturesLeaveInconclusiveIsTakenAgainWithTheLearnedOnes) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  const Map taught = teach_path(dir, Config::builtin_default());
  {
    LearnedMapWriter writer(dir, {/*fsync=*/false});
    for (std::size_t i = 0; i < taught.local_map_count(); ++i) {
      const Features& real = taught.local_map(i)->features;
      LearnedLocalMap record;
      record.index = std::uint32_t(i);
      record.generation = 1;
      record.features.info = real.info;
      record.features.keypoints = real.keypoints;
      record.features.keypoints.insert(record.features.keypoints.end(), real.keypoints.begin(),
                                       real.keypoints.end());
      cv::vconcat(~real.descriptors, real.descriptors, record.features.descriptors);
      record.ratings.assign(record.features.keypoints.size(), 0.f);
      record.origins.assign(real.keypoints.size(), FeatureOrigin::Taught);
      record.origins.resize(record.features.keypoints.size(), FeatureOrigin::Learned);
      writer.append(record);
    }
    writer.commit();
  }
  const RepeatRun run = repeat_from(Map::load(dir), {0.0, 0.0, 0.15}, RepeatMode::ProfileAndVision);
  ASSERT_FALSE(run.steps.empty());
  ASSERT_TRUE(run.steps.front().conclusive);
  EXPECT_NEAR(run.steps.front().shift_px, 60.0, 4.0);
  EXPECT_NEAR(run.end.theta, 0.0, 0.02);
}

TEST(Repeat, ProfileOnlyKeepsTheHeadingError) {
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "map", Config::builtin_default());
  const RepeatRun run = repeat_from(map, {0.0, 0.0, 0.15}, RepeatMode::ProfileOnly);
  EXPECT_NEAR(run.end.theta, 0.15, 1e-9);
  EXPECT_EQ(run.steps.front().matches, 0);
}

TEST(Repeat, VisionOnlyDrivesAtConstantSpeedWithoutTheProfileTurn) {
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "map", Config::builtin_default());
  const RepeatRun run = repeat_from(map, {0.0, 0.0, 0.0}, RepeatMode::VisionOnly);
  for (const TelemetryRecord& step : run.steps) EXPECT_EQ(step.command.linear, 0.3);
}

TEST(Repeat, TraversalsLoopThePathCarryingTheOvershootOver) {
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "map", Config::builtin_default());
  const RepeatRun run = repeat_from(map, {}, RepeatMode::ProfileOnly, 3);
  ASSERT_EQ(run.result.loops.size(), 3u);
  EXPECT_EQ(run.steps.back().traversal, 2);
  // The robot drove three path lengths in all, to within one control step.
  EXPECT_NEAR(run.end.x, 3 * map.length(), 0.021);
  for (const TelemetryRecord& step : run.steps) EXPECT_LT(step.distance, map.length());
}

// The fake robot drives 2 cm a step along x, odometry and ground truth alike; a loop ends where
// the distance reached the path's end, not at the step after, up to 2 cm past it.
TEST(Repeat, ALoopEndsWhereItsDistanceReachedThePathsEnd) {
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "map", Config::builtin_default());
  const RepeatRun run = repeat_from(map, {}, RepeatMode::ProfileOnly, 3);
  ASSERT_EQ(run.result.loops.size(), 3u);
  for (std::size_t k = 0; k < run.result.loops.size(); ++k) {
    const LoopEnd& end = run.result.loops[k];
    ASSERT_TRUE(end.ground_truth);
    EXPECT_NEAR(end.ground_truth->x, (k + 1) * map.length(), 1e-6) << "loop " << k + 1;
    EXPECT_NEAR(end.odometry.x, (k + 1) * map.length(), 1e-6) << "loop " << k + 1;
    EXPECT_NEAR(end.time, (k + 1) * map.length() / 0.2, 1e-6) << "loop " << k + 1;
  }
}

TEST(Repeat, SlowsDownAfterAStreakOfInconclusiveVotes) {
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "map", Config::builtin_default());
  const Config config = Config::from_json(
      {{"repeat", {{"inconclusive_streak", 5}, {"inconclusive_speed", 0.5}}}}, "test config");
  RepeatSettings settings = repeat_settings(config);
  ASSERT_EQ(settings.inconclusive_streak, 5);
  ASSERT_EQ(settings.inconclusive_speed, 0.5);
  // No vote has a million inliers: every step is inconclusive.
  const Config never = Config::from_json(
      {{"voting", {{"name", "histogram"}, {"params", {{"min_support", 100000}}}}}}, "test config");
  for (const Config* voting : {&never, &config}) {
    test::FakeRobot robot(kStraight);
    std::vector<TelemetryRecord> steps;
    RunHooks hooks;
    hooks.on_step = [&](const StepSnapshot& step) { steps.push_back(*step.record); };
    repeat(robot, make_aligner(*voting, test::build_registry()), map, settings, hooks);
    ASSERT_GT(steps.size(), 10u);
    for (size_t i = 0; i < steps.size(); ++i) {
      const bool slowed = voting == &never && i >= 4;
      EXPECT_EQ(steps[i].conclusive, voting != &never) << "step " << i;
      EXPECT_DOUBLE_EQ(steps[i].command.linear, slowed ? 0.1 : 0.2) << "step " << i;
    }
  }
}

TEST(Repeat, SlowDownScalesTheProfileTurnWithTheSpeed) {
  // A quarter circle of radius 1 m at 0.2 m/s, driven by the profile alone at half speed: the
  // turn rate halves with the speed, so the robot still drives the taught curve.
  const std::vector<test::FakeRobot::Segment> arc = {{0.2, 0.2, 1.5}};
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "arc", Config::builtin_default(), arc);
  const Config never = Config::from_json(
      {{"voting", {{"name", "histogram"}, {"params", {{"min_support", 100000}}}}}}, "test config");
  std::vector<double> ends;
  for (int streak : {0, 1}) {
    test::FakeRobot robot(arc);
    RepeatSettings settings;
    settings.inconclusive_streak = streak;
    settings.inconclusive_speed = 0.5;
    std::vector<TelemetryRecord> steps;
    RunHooks hooks;
    hooks.on_step = [&](const StepSnapshot& step) { steps.push_back(*step.record); };
    repeat(robot, make_aligner(never, test::build_registry()), map, settings, hooks);
    EXPECT_NEAR(steps.back().command.linear, streak ? 0.1 : 0.2, 1e-9);
    ends.push_back(robot.ground_truth()->theta);
  }
  EXPECT_NEAR(ends[1], ends[0], 0.03);
}

// A localiser sure that the robot is `limit` metres behind the taught place, which it takes up
// at `rate` metres per metre driven: it holds the replayed profile back meanwhile.
class HoldingBack final : public Localiser {
 public:
  HoldingBack(double rate, double limit) : rate_(rate), limit_(limit) {}
  Localisation localise(const LocaliserInput& in) override {
    Localisation at;
    at.correction = std::max(limit_, -rate_ * in.distance);
    at.replay_pace = at.correction > limit_ ? 1.0 - rate_ : 1.0;
    at.map_index = in.map->nearest_local_map(in.distance + at.correction);
    return at;
  }
  void reset() override {}

 private:
  double rate_, limit_;
};

TEST(Repeat, AProfileHeldBackByTheLocaliserStillTurnsTheTaughtAngle) {
  // A straight, a quarter circle of radius 1 m and a straight. The correction holds the profile
  // back at half the pace until 0.8 m behind, so the first 0.6 m of the curve replay at half
  // pace: the robot still turns the taught 90 degrees.
  const std::vector<test::FakeRobot::Segment> corner = {
      {0.2, 0.0, 0.2}, {0.2, 0.2, 0.5 * M_PI}, {0.2, 0.0, 1.0}};
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "corner", Config::builtin_default(), corner);
  for (const double hold : {0.0, 0.5}) {
    test::FakeRobot robot(corner);
    RepeatSettings settings;
    settings.mode = RepeatMode::ProfileOnly;
    settings.localiser = std::make_shared<HoldingBack>(hold, -0.8);
    std::vector<TelemetryRecord> steps;
    RunHooks hooks;
    hooks.on_step = [&](const StepSnapshot& step) { steps.push_back(*step.record); };
    repeat(robot, make_aligner(Config::builtin_default(), test::build_registry()), map, settings,
           hooks);
    ASSERT_FALSE(steps.empty());
    EXPECT_EQ(steps.front().replay_pace, hold > 0.0 ? 0.5 : 1.0) << "hold " << hold;
    EXPECT_EQ(steps.back().replay_pace, 1.0) << "hold " << hold;
    EXPECT_NEAR(steps.back().distance_correction, hold > 0.0 ? -0.8 : 0.0, 1e-9) << "hold " << hold;
    EXPECT_NEAR(robot.ground_truth()->theta, 0.5 * M_PI, 0.03) << "hold " << hold;
  }
}

// A localiser that takes the odometric distance as it is, finds the path closed at `closes` and
// the robot `lateral` metres to its left.
class Scripted final : public Localiser {
 public:
  Scripted(std::optional<double> closes, std::optional<double> lateral)
      : closes_(closes), lateral_(lateral) {}
  Localisation localise(const LocaliserInput& in) override {
    Localisation at;
    at.map_index = in.map->nearest_local_map(in.distance);
    at.lateral = lateral_;
    return at;
  }
  void reset() override {}
  std::optional<double> closes_at(const LocaliserInput&) override { return closes_; }

 private:
  std::optional<double> closes_, lateral_;
};

RepeatRun repeat_scripted(const Map& map, std::shared_ptr<Localiser> localiser, int traversals,
                          double lateral_lookahead = 0.0) {
  test::FakeRobot robot(kStraight);
  RepeatSettings settings;
  settings.traversals = traversals;
  settings.localiser = std::move(localiser);
  settings.lateral_lookahead = lateral_lookahead;
  RepeatRun run;
  RunHooks hooks;
  hooks.on_step = [&](const StepSnapshot& step) { run.steps.push_back(*step.record); };
  run.result = repeat(robot, make_aligner(Config::builtin_default(), test::build_registry()), map,
                      settings, hooks);
  run.end = *robot.ground_truth();
  return run;
}

// Where the localiser finds that the path meets its start before the operator's end, every loop
// ends there; a place at or past the end, where the profile stops, is not taken.
TEST(Repeat, ALoopEndsWhereTheLocaliserFindsThePathClosed) {
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "map", Config::builtin_default());
  const double closes = map.repeat_length() - 0.1;
  const RepeatRun run = repeat_scripted(map, std::make_shared<Scripted>(closes, std::nullopt), 3);
  ASSERT_EQ(run.result.loops.size(), 3u);
  for (std::size_t k = 0; k < run.result.loops.size(); ++k)
    EXPECT_NEAR(run.result.loops[k].ground_truth->x, (k + 1) * closes, 1e-5) << "loop " << k + 1;
  for (const double beyond : {map.repeat_length(), map.repeat_length() + 0.1, 0.0}) {
    const RepeatRun past = repeat_scripted(map, std::make_shared<Scripted>(beyond, std::nullopt), 2);
    ASSERT_EQ(past.result.loops.size(), 2u);
    EXPECT_NEAR(past.result.loops[1].ground_truth->x, 2 * map.repeat_length(), 1e-5)
        << "closes at " << beyond;
  }
}

// The robot on the taught heading, 0.1 m left of the path: the vote sees no heading error, and
// with lateral_lookahead 0.5 m the repeat steers to the right by atan(0.1 / 0.5) times the gain;
// with 0 by the vote alone.
TEST(Repeat, SteersTowardThePathWhereTheLocaliserMeasuredItsSide) {
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "map", Config::builtin_default());
  for (const double lookahead : {0.0, 0.5}) {
    const RepeatRun run = repeat_scripted(map, std::make_shared<Scripted>(std::nullopt, 0.1), 1,
                                          lookahead);
    const TelemetryRecord& first = run.steps.front();
    ASSERT_TRUE(first.conclusive);
    ASSERT_TRUE(first.lateral);
    EXPECT_EQ(*first.lateral, 0.1);
    EXPECT_NEAR(first.bearing_rad, 0.0, 0.005);
    const double toward = lookahead > 0.0 ? -std::atan(0.1 / lookahead) : 0.0;
    EXPECT_NEAR(first.correction, first.bearing_rad + toward, 1e-9) << "lookahead " << lookahead;
  }
}

TEST(Repeat, RefusesAMapTaughtWithAnotherDescriptor) {
  test::TempDir temp;
  const Map map = teach_path(temp.path() / "map",
                             Config::from_json({{"feature", {{"detector", "orb"}}}}, "test config"));
  const Config brief = Config::from_json(
      {{"feature", {{"detector", "agast"}, {"descriptor", "brief"}}}}, "test config");
  const Aligner aligner = make_aligner(brief, test::build_registry());
  test::FakeRobot robot(kStraight);
  try {
    repeat(robot, aligner, map, RepeatSettings{});
    FAIL() << "a map of ORB descriptors was repeated with BRIEF";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find((temp.path() / "map").string()), std::string::npos) << message;
    EXPECT_NE(message.find("\"orb\""), std::string::npos) << message;
    EXPECT_NE(message.find("\"brief\""), std::string::npos) << message;
  }
}

TEST(Telemetry, WritesCsvAndJsonLines) {
  test::TempDir temp;
  TelemetryRecord record;
  record.distance = 1.5;
  record.shift_px = -3.25;
  record.ground_truth = Pose2D{1.0, 2.0, 0.5};
  record.lateral = -0.04;
  {
    TelemetryWriter csv(temp.path() / "t.csv");
    TelemetryWriter jsonl(temp.path() / "t.jsonl");
    for (auto* writer : {&csv, &jsonl}) {
      writer->write(record);
      record.ground_truth.reset();
      record.lateral.reset();
      writer->write(record);
      record.ground_truth = Pose2D{1.0, 2.0, 0.5};
      record.lateral = -0.04;
    }
  }
  std::ifstream csv(temp.path() / "t.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), std::count(row.begin(), row.end(), ','));
  EXPECT_NE(row.find("-3.25"), std::string::npos);
  std::ifstream jsonl(temp.path() / "t.jsonl");
  std::string first, second;
  std::getline(jsonl, first);
  std::getline(jsonl, second);
  EXPECT_EQ(nlohmann::json::parse(first).at("ground_truth").at("y"), 2.0);
  EXPECT_EQ(nlohmann::json::parse(first).at("lateral"), -0.04);
  EXPECT_FALSE(nlohmann::json::parse(second).contains("ground_truth"));
  EXPECT_FALSE(nlohmann::json::parse(second).contains("lateral"));
}

}  // namespace
}  // namespace bearnav
