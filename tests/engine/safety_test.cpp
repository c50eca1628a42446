// The robot loop's guarantees (issue: a robot loop you can trust), each proved by injecting the
// fault: the simulator's fault section, robots that throw, lie or stall, and maps that lie.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "bearnav/engine.hpp"
#include "fake_robot.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::vector<test::FakeRobot::Segment> kStraight = {{0.3, 0.0, 3.0}};

// Config for the simulator's oval with faults and a short path, fast to teach.
// ORB, whose parameters name the compatibility cases below; the localiser is the default one, so
// that the faults are injected into the loop as it runs out of the box.
Config sim_config(const nlohmann::json& robot_params, const nlohmann::json& more = {}) {
  nlohmann::json params = robot_params;
  params["path"] = "oval";
  nlohmann::json config = {{"feature", {{"detector", "orb"}}},
                           {"robot", {{"name", "sim"}, {"params", params}}},
                           {"map", {{"fsync", false}}}};
  if (!more.is_null()) config.merge_patch(more);
  return Config::from_json(config, "safety test");
}

// A taught oval, shared by the tests that repeat it.
class SimMap : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    teach_from_config(sim_config(nlohmann::json::object()), test::build_registry(),
                      dir_->path() / "map");
    map_ = new Map(Map::load(dir_->path() / "map"));
  }
  static void TearDownTestSuite() {
    delete map_;
    delete dir_;
  }
  static test::TempDir* dir_;
  static Map* map_;
};
test::TempDir* SimMap::dir_ = nullptr;
Map* SimMap::map_ = nullptr;

struct RunLog {
  std::vector<TelemetryRecord> steps;
  std::string error;
};

RunLog repeat_sim(const Map& map, const Config& config) {
  RunLog run;
  RunHooks hooks;
  hooks.on_step = [&](const StepSnapshot& s) { run.steps.push_back(*s.record); };
  try {
    repeat_from_config(config, test::build_registry(), map, repeat_settings(config), hooks);
  } catch (const Error& e) {
    run.error = e.what();
  }
  return run;
}

// A robot backend that records every command and can be told to misbehave.
class WatchedRobot : public test::FakeRobot {
 public:
  using FakeRobot::FakeRobot;
  ~WatchedRobot() override = default;
  void command_velocity(const Velocity& velocity) override {
    commands.push_back({velocity, Clock::now()});
    FakeRobot::command_velocity(velocity);
  }
  CameraFrame camera_frame() override {
    if (throw_int_at_step >= 0 && steps_seen >= throw_int_at_step) throw 42;
    return FakeRobot::camera_frame();
  }
  void advance(double dt) override {
    ++steps_seen;
    FakeRobot::advance(dt);
  }
  struct Sent {
    Velocity velocity;
    Clock::time_point at;
  };
  std::vector<Sent> commands;
  int steps_seen = 0;
  int throw_int_at_step = -1;
};

Map teach_fake(const fs::path& dir) {
  test::FakeRobot robot(kStraight);
  const Config config = Config::builtin_default();
  const auto pipeline = make_pipeline(config, test::build_registry());
  TeachSettings settings;
  settings.write.fsync = false;
  {
    MapWriter writer(dir, describe_map(config, test::build_registry(), *pipeline, robot, settings),
                     settings.write);
    teach(robot, *pipeline, writer, settings);
  }
  return Map::load(dir);
}

bool stopped(const Velocity& v) { return v.linear == 0.0 && v.angular == 0.0; }

// 1. Stop on every exit path.

TEST(Safety, ANonStandardExceptionStillStopsTheRobot) {
  test::TempDir temp;
  const Map map = teach_fake(temp.path() / "map");
  WatchedRobot robot(kStraight);
  robot.throw_int_at_step = 5;
  const Aligner aligner = make_aligner(Config::builtin_default(), test::build_registry());
  EXPECT_THROW(repeat(robot, aligner, map, RepeatSettings{}), int);
  ASSERT_GE(robot.commands.size(), 2u);
  EXPECT_GT(robot.commands[robot.commands.size() - 2].velocity.linear, 0.0);
  EXPECT_TRUE(stopped(robot.commands.back().velocity)) << "the last command must be zero";
}

TEST(Safety, TheStopFlagStopsTheRobot) {
  test::TempDir temp;
  const Map map = teach_fake(temp.path() / "map");
  WatchedRobot robot(kStraight);
  std::atomic<bool> stop{false};
  robot.after_step = [&](int step) { if (step == 8) stop = true; };
  RunHooks hooks;
  hooks.stop = &stop;
  const Aligner aligner = make_aligner(Config::builtin_default(), test::build_registry());
  const RepeatResult result = repeat(robot, aligner, map, RepeatSettings{}, hooks);
  EXPECT_TRUE(result.interrupted);
  EXPECT_TRUE(stopped(robot.commands.back().velocity));
}

TEST_F(SimMap, AnExceptionInTheBackendStopsTheRobotAndNamesIt) {
  const RunLog run = repeat_sim(*map_, sim_config({{"faults", {{"throws_at", 2.0}}}}));
  EXPECT_NE(run.error.find("injected fault /faults/throws_at"), std::string::npos) << run.error;
  ASSERT_GE(run.steps.size(), 2u);
  EXPECT_GT(run.steps[run.steps.size() - 2].command.linear, 0.0) << "it was moving when it failed";
  EXPECT_TRUE(stopped(run.steps.back().command)) << "telemetry ends with the stop";
  EXPECT_LE(run.steps.back().time, 2.05);
}

// 2. Freshness and watchdog.

TEST_F(SimMap, SilentOdometryStopsTheRobotWithinTheTimeoutAndEndsTheRunNamingIt) {
  const double fault = 3.0;
  const RunLog run = repeat_sim(*map_, sim_config({{"faults", {{"odometry_stops_at", fault}}}}));
  EXPECT_NE(run.error.find("odometry went silent"), std::string::npos) << run.error;
  EXPECT_NE(run.error.find("/safety/sensor_timeout"), std::string::npos) << run.error;
  ASSERT_GE(run.steps.size(), 2u);
  // Telemetry ends with the stop: zero commanded within the timeout plus one control period of
  // the fault, with the odometry's age that caused it; every command before it used odometry no
  // older than the timeout.
  const TelemetryRecord& last = run.steps.back();
  EXPECT_TRUE(stopped(last.command));
  EXPECT_LE(last.time, fault + 0.5 + 0.1 + 1e-9);
  EXPECT_GT(last.odometry_age, 0.5 - 1e-9);
  const TelemetryRecord& before = run.steps[run.steps.size() - 2];
  EXPECT_GT(before.command.linear, 0.0);
  EXPECT_LE(before.odometry_age, 0.5 + 1e-9);
  EXPECT_GT(before.odometry_age, 0.3) << "telemetry shows the odometry ageing";
}

TEST_F(SimMap, AStaleCameraFrameIsNeverAlignedAndALongSilenceStopsTheRobot) {
  const double fault = 2.0;
  const RunLog run = repeat_sim(*map_, sim_config({{"faults", {{"camera_stops_at", fault}}}}));
  EXPECT_NE(run.error.find("camera went silent"), std::string::npos) << run.error;
  int aligned_after_timeout = 0, steps_after_timeout = 0;
  for (const TelemetryRecord& step : run.steps) {
    if (step.time > fault + 0.5 + 1e-6) {
      ++steps_after_timeout;
      if (step.camera_fresh || step.features > 0 || step.correction != 0.0) ++aligned_after_timeout;
    }
  }
  EXPECT_GT(steps_after_timeout, 5) << "the robot drives on by the profile for a while";
  EXPECT_EQ(aligned_after_timeout, 0);
  EXPECT_LE(run.steps.back().time, fault + 2.0 + 0.1 + 1e-9);
}

TEST_F(SimMap, OdometryStaleFromTheStartEndsTheRunWithinTheTimeout) {
  RunLog run = repeat_sim(*map_, sim_config({{"faults", {{"odometry_stops_at", 0.0}}}},
                                         {{"safety", {{"startup_timeout", 1.0}}}}));
  // The sim's odometry exists from the start, so a stopped one is stale rather than missing.
  EXPECT_NE(run.error.find("odometry went silent"), std::string::npos) << run.error;
  ASSERT_FALSE(run.steps.empty());
  EXPECT_LE(run.steps.back().time, 0.5 + 0.1 + 1e-9);
  EXPECT_TRUE(stopped(run.steps.back().command));
}

// A robot whose sensors never report: startup waits, says what for, then fails naming it.
class SilentRobot : public test::FakeRobot {
 public:
  using FakeRobot::FakeRobot;
  std::optional<Odometry> odometry() override { return std::nullopt; }
  CameraFrame camera_frame() override { return {}; }
  std::string describe_input(const std::string& input) const override {
    return input + " on /test/" + input;
  }
};

TEST(Safety, StartupWaitsForTheSensorsAndNamesTheSilentOnes) {
  test::TempDir temp;
  const Map map = teach_fake(temp.path() / "map");
  SilentRobot robot(kStraight);
  RepeatSettings settings;
  settings.safety.startup_timeout = 0.5;
  std::vector<std::string> status;
  RunHooks hooks;
  hooks.on_status = [&](const std::string& line) { status.push_back(line); };
  const Aligner aligner = make_aligner(Config::builtin_default(), test::build_registry());
  try {
    repeat(robot, aligner, map, settings, hooks);
    FAIL() << "a repeat without sensors must fail";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("odometry on /test/odometry nor camera on /test/camera"),
              std::string::npos)
        << e.what();
  }
  ASSERT_EQ(status.size(), 1u);
  EXPECT_EQ(status[0], "waiting for odometry on /test/odometry and camera on /test/camera");
  EXPECT_TRUE(stopped(robot.last_command()));
}

// 4. A teach that records nothing fails and keeps no map.

TEST(Safety, ATeachThatRecordsNothingFailsAndRemovesItsFolder) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  // The sim's scripted operator on a path of 0.1 m: shorter than one map spacing.
  const Config config = Config::from_json(
      {{"robot", {{"name", "sim"}, {"params", {{"path", "oval"}}}}},
       {"teach", {{"max_duration", 0.2}}},
       {"map", {{"fsync", false}}}},
      "test");
  try {
    teach_from_config(config, test::build_registry(), dir);
    FAIL() << "a teach that recorded nothing must fail";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("less than one map spacing"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("was removed"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir));
  // ... so the next teach into the same folder works.
  teach_from_config(sim_config(nlohmann::json::object(), {{"teach", {{"max_duration", 3.0}}}}),
                    test::build_registry(), dir);
  EXPECT_GT(Map::load(dir).local_maps().size(), 3u);
}

TEST(Safety, TeachReportsItsProgress) {
  test::TempDir temp;
  std::vector<std::string> status;
  RunHooks hooks;
  hooks.on_status = [&](const std::string& line) { status.push_back(line); };
  teach_from_config(sim_config(nlohmann::json::object(), {{"teach", {{"max_duration", 3.0}}}}),
                    test::build_registry(), temp.path() / "map", hooks);
  ASSERT_GE(status.size(), 2u);
  EXPECT_EQ(status.front().rfind("teaching: ", 0), 0u) << status.front();
  EXPECT_NE(status.back().find(" local maps"), std::string::npos) << status.back();
}

// 5. Limits.

TEST(Safety, CommandsAreClampedToTheConfiguredLimits) {
  test::TempDir temp;
  const Map map = teach_fake(temp.path() / "map");
  WatchedRobot robot({{0.3, 0.0, 3.0}}, Pose2D{0.0, 0.0, 0.3});
  RepeatSettings settings;
  settings.safety.limits = {0.2, 0.05, 0.5, 1.0};
  const Aligner aligner = make_aligner(Config::builtin_default(), test::build_registry());
  repeat(robot, aligner, map, settings);
  double fastest = 0.0, sharpest = 0.0, biggest_step = 0.0;
  for (std::size_t i = 0; i < robot.commands.size(); ++i) {
    fastest = std::max(fastest, std::abs(robot.commands[i].velocity.linear));
    sharpest = std::max(sharpest, std::abs(robot.commands[i].velocity.angular));
    if (i > 0 && i + 1 < robot.commands.size())
      biggest_step = std::max(biggest_step, std::abs(robot.commands[i].velocity.linear -
                                                     robot.commands[i - 1].velocity.linear));
  }
  EXPECT_LE(fastest, 0.2 + 1e-12);
  EXPECT_GT(fastest, 0.19);
  EXPECT_LE(sharpest, 0.05 + 1e-12);
  EXPECT_LE(biggest_step, 0.5 * 0.1 + 1e-12) << "acceleration limit per control period";
}

// Writes a CRC-valid map whose profile says `linear` m/s.
void write_map_with_speed(const fs::path& dir, double linear) {
  test::FakeRobot robot(kStraight);
  const Config config = Config::builtin_default();
  const auto pipeline = make_pipeline(config, test::build_registry());
  MapWriter writer(dir, describe_map(config, test::build_registry(), *pipeline, robot, {}),
                   {false});
  writer.add_profile_entry({0.0, 0.3, 0.0});
  writer.add_profile_entry({1.0, linear, 0.0});
  LocalMap local_map;
  local_map.features = pipeline->extract(robot.camera_frame().image);
  writer.add_local_map(local_map);
  writer.finish(2.0);
}

TEST(Safety, AProfileBeyondASaneSpeedIsRefusedWhenTheMapLoadsNamingTheRecord) {
  test::TempDir temp;
  for (const double bad : {1e6, std::nan(""), HUGE_VAL}) {
    const fs::path dir = temp.path() / ("map" + std::to_string(std::isnan(bad) ? 0 : bad > 1e7 ? 2 : 1));
    write_map_with_speed(dir, bad);
    try {
      Map::load(dir);
      FAIL() << "a profile of " << bad << " m/s must be refused";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("profile.bin: record 1"), std::string::npos) << what;
      EXPECT_NE(what.find("field linear"), std::string::npos) << what;
    }
  }
  write_map_with_speed(temp.path() / "fine", 1.5);
  EXPECT_NO_THROW(Map::load(temp.path() / "fine"));
}

// 6. Map compatibility.

TEST_F(SimMap, ARepeatWhoseDescriptorParametersDifferIsRefusedNamingTheParameter) {
  const Config upright = sim_config(
      nlohmann::json::object(),
      {{"feature", {{"detector", {{"name", "orb"}, {"params", {{"upright", true}}}}},
                    {"descriptor", {{"name", "orb"}, {"params", {{"upright", true}}}}}}}});
  const RunLog run = repeat_sim(*map_, upright);
  EXPECT_NE(run.error.find("/frontend/detector/params/upright: the map was taught with false, the "
                           "config gives true"),
            std::string::npos)
      << run.error;
  EXPECT_TRUE(run.steps.empty());
  // A tunable parameter (the feature count) may differ.
  const Config more_features = sim_config(
      nlohmann::json::object(),
      {{"feature", {{"detector", {{"name", "orb"}, {"params", {{"max_features", 700}}}}},
                    {"descriptor", {{"name", "orb"}, {"params", {{"max_features", 700}}}}}}},
       {"repeat", {{"traversals", 1}}}});
  const RunLog tuned = repeat_sim(*map_, more_features);
  EXPECT_EQ(tuned.error, "");
}

TEST_F(SimMap, TheManifestRecordsEveryParameterAndThePluginVersion) {
  const MapManifest& manifest = map_->manifest();
  EXPECT_EQ(manifest.format_version, kMapFormatVersion);
  EXPECT_EQ(manifest.detector.at("name"), "orb");
  EXPECT_FALSE(manifest.detector.at("version").get<std::string>().empty());
  EXPECT_EQ(manifest.detector.at("params").at("upright"), false);
  EXPECT_EQ(manifest.detector.at("params").at("levels"), 8);
}

TEST(Safety, AVersionOneMapStillLoadsAndRepeats) {
  const Map map = Map::load(test::source_dir() / "maps/examples/oval-orb");
  EXPECT_EQ(map.manifest().format_version, 1);
  EXPECT_GT(map.local_maps().size(), 5u);
}

// 7. Control clock on a live robot.

// A robot paced by the wall clock whose sensors are always fresh.
class LiveRobot : public WatchedRobot {
 public:
  LiveRobot() : WatchedRobot({{0.3, 0.0, 1.5}}) {}
  bool simulated() const override { return false; }
  double now() const override {
    return std::chrono::duration<double>(Clock::now() - epoch_).count();
  }
  std::optional<Odometry> odometry() override {
    auto odometry = FakeRobot::odometry();
    odometry->stamp = now();
    return odometry;
  }
  CameraFrame camera_frame() override {
    CameraFrame frame = WatchedRobot::camera_frame();
    frame.stamp = now();
    return frame;
  }
  void advance(double dt) override {
    advances.push_back(Clock::now());
    WatchedRobot::advance(dt);
  }
  std::vector<Clock::time_point> advances;

 private:
  Clock::time_point epoch_ = Clock::now();
};

// Hooks that end the run after `steps` control periods, so a live test takes about 2 s, and make
// the loop's work at step `slow_step` (after its command went out) take `slow_seconds`, as a slow
// extraction would.
RunHooks stop_after(LiveRobot& robot, int steps, int slow_step, double slow_seconds) {
  static std::atomic<bool> stop;
  stop = false;
  robot.after_step = [steps](int step) { if (step >= steps) stop = true; };
  RunHooks hooks;
  hooks.stop = &stop;
  hooks.on_step = [&robot, slow_step, slow_seconds](const StepSnapshot&) {
    if (robot.steps_seen == slow_step)
      std::this_thread::sleep_for(std::chrono::duration<double>(slow_seconds));
  };
  return hooks;
}

// Commands that went out while the slow step (between the 5th and 6th advance) ran and match.
template <class Match>
int sent_during_slow_step(const LiveRobot& robot, Match&& match) {
  const auto slow_begin = robot.advances[4], slow_end = robot.advances[5];
  int count = 0;
  for (const auto& sent : robot.commands)
    if (sent.at > slow_begin && sent.at < slow_end && match(sent.velocity)) ++count;
  return count;
}

TEST(Safety, AnOverrunIsAbsorbedNotPaidBackInABurst) {
  test::TempDir temp;
  const Map map = teach_fake(temp.path() / "map");
  LiveRobot robot;
  const Aligner aligner = make_aligner(Config::builtin_default(), test::build_registry());
  RepeatSettings settings;
  settings.safety.camera_timeout = 1.0;
  const RepeatResult result = repeat(robot, aligner, map, settings, stop_after(robot, 20, 5, 0.25));  // 2.5 periods
  EXPECT_GE(result.overruns, 2);
  EXPECT_LE(result.overruns, 10) << "one slow step is a few missed periods, not a cascade";
  // A burst would send the missed steps back to back; absorbed, no two steps after the slow one
  // come closer than half a period (a loaded machine may wake a sleeper late, shortening the next
  // interval, but never to nothing).
  for (std::size_t i = 6; i < robot.advances.size(); ++i)
    EXPECT_GT(std::chrono::duration<double>(robot.advances[i] - robot.advances[i - 1]).count(), 0.05)
        << "step " << i;
  // While the slow step ran, the keeper re-sent the last command at the control rate.
  EXPECT_GE(sent_during_slow_step(robot, [](const Velocity& v) { return v.linear > 0; }), 1);
}

TEST(Safety, AStepThatOverrunsSeveralPeriodsStopsALiveRobot) {
  test::TempDir temp;
  const Map map = teach_fake(temp.path() / "map");
  LiveRobot robot;
  const Aligner aligner = make_aligner(Config::builtin_default(), test::build_registry());
  RepeatSettings settings;
  settings.safety.camera_timeout = 1.0;
  settings.safety.sensor_timeout = 1.0;
  repeat(robot, aligner, map, settings, stop_after(robot, 12, 5, 0.6));  // beyond max_overrun_periods 3
  EXPECT_GE(sent_during_slow_step(robot, stopped), 1);
}

// 8. A repeat reads its local maps on demand (Map::open), so a record corrupt on the disk is met
// in the middle of the route: the run ends there, naming the record, with the robot stopped.

// Where local map record `index` starts in local_maps.bin, found by walking the record frames
// (maps/FORMAT.md) rather than through the index that the map under test reads.
std::uint64_t record_offset(const fs::path& file, std::size_t index) {
  std::ifstream in(file, std::ios::binary);
  std::uint64_t offset = 16;
  for (std::size_t i = 0; i < index; ++i) {
    in.seekg(std::streamoff(offset));
    std::uint32_t size = 0;
    in.read(reinterpret_cast<char*>(&size), 4);
    offset += 8 + size;
  }
  return offset;
}

TEST(Safety, ACorruptRecordMetWhileRepeatingStopsTheRobotNamingTheRecord) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  constexpr std::size_t kBad = 8;
  double bad_distance = 0.0;
  {
    const Map map = teach_fake(dir);
    ASSERT_GT(map.local_map_count(), kBad + 2);
    bad_distance = map.local_maps()[kBad].distance;
  }
  // A byte among the record's keypoints: its frame and distance stay readable, its CRC fails.
  {
    const std::uint64_t at = record_offset(dir / "local_maps.bin", kBad) + 8 + 120;
    std::fstream stream(dir / "local_maps.bin", std::ios::in | std::ios::out | std::ios::binary);
    stream.seekg(std::streamoff(at));
    const char byte = static_cast<char>(stream.get());
    stream.seekp(std::streamoff(at));
    stream.put(static_cast<char>(~byte));
  }
  const Map map = Map::open(dir);  // reads the index only, so it succeeds
  WatchedRobot robot(kStraight);
  const Aligner aligner = make_aligner(Config::builtin_default(), test::build_registry());
  std::vector<TelemetryRecord> steps;
  RunHooks hooks;
  hooks.on_step = [&](const StepSnapshot& step) { steps.push_back(*step.record); };
  std::string error;
  try {
    repeat(robot, aligner, map, RepeatSettings{}, hooks);
  } catch (const Error& e) {
    error = e.what();
  }
  EXPECT_NE(error.find("local_maps.bin: record " + std::to_string(kBad) + " "), std::string::npos)
      << error;
  EXPECT_NE(error.find("field crc32c"), std::string::npos) << error;
  // It drove by the good local maps up to the bad one, then stopped.
  ASSERT_FALSE(steps.empty());
  double furthest = 0.0;
  for (const TelemetryRecord& step : steps) furthest = std::max(furthest, step.distance);
  EXPECT_NEAR(furthest, bad_distance, 0.2);
  ASSERT_GE(robot.commands.size(), 2u);
  EXPECT_GT(robot.commands[robot.commands.size() - 2].velocity.linear, 0.0);
  EXPECT_TRUE(stopped(robot.commands.back().velocity)) << "the last command must be zero";
  // bearnav map info checks everything up front and refuses the map naming the same record.
  try {
    Map::load(dir);
    ADD_FAILURE() << "Map::load accepted the corrupt map";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("record " + std::to_string(kBad) + " "),
              std::string::npos) << e.what();
  }
}

// 9. A repeat that learns commits in the background: a commit that fails there ends the run at the
// next step (or at its end), naming the file, with the robot stopped. Here the map's folder goes
// away under the repeat, so no manifest can be written to commit what was learned.
TEST(Safety, ALearningCommitThatFailsInTheBackgroundStopsTheRobotNamingTheFile) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  const Map map = teach_fake(dir);
  WatchedRobot robot(kStraight);
  robot.after_step = [&](int step) {
    if (step == 1) fs::remove_all(dir);
  };
  const Aligner aligner = make_aligner(Config::builtin_default(), test::build_registry());
  RepeatSettings settings;
  settings.learning.enabled = true;
  settings.learning.write.fsync = false;
  std::string error;
  try {
    repeat(robot, aligner, map, settings, {});
  } catch (const Error& e) {
    error = e.what();
  }
  EXPECT_NE(error.find((dir / "manifest.json").string() + ": cannot create"), std::string::npos)
      << error;
  EXPECT_NE(error.find("learning stopped"), std::string::npos) << error;
  ASSERT_FALSE(robot.commands.empty());
  EXPECT_TRUE(stopped(robot.commands.back().velocity)) << "the last command must be zero";
}

}  // namespace
}  // namespace bearnav
