// A repeat reads its local maps on demand (Map::open), so a record that is corrupt on the disk
// is met in the middle of the route: the run must end there, naming the record, with the robot
// stopped.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "bearnav/engine.hpp"
#include "fake_robot.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;

const std::vector<test::FakeRobot::Segment> kStraight = {{0.3, 0.0, 3.0}};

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

void flip_byte(const fs::path& file, std::uint64_t offset) {
  std::fstream stream(file, std::ios::in | std::ios::out | std::ios::binary);
  stream.seekg(std::streamoff(offset));
  const char byte = static_cast<char>(stream.get());
  stream.seekp(std::streamoff(offset));
  stream.put(static_cast<char>(~byte));
}

TEST(LazyMapRepeat, ACorruptRecordMetOnTheWayStopsTheRobotNamingTheRecord) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  const Config config = Config::builtin_default();
  {
    test::FakeRobot robot(kStraight);
    const auto pipeline = make_pipeline(config, test::build_registry());
    TeachSettings settings;
    settings.write.fsync = false;
    MapWriter writer(dir, describe_map(config, test::build_registry(), *pipeline, robot, settings),
                     settings.write);
    teach(robot, *pipeline, writer, settings);
  }
  constexpr std::size_t kBad = 8;
  double bad_distance = 0.0;
  {
    const Map map = Map::load(dir);
    ASSERT_GT(map.local_map_count(), kBad + 2);
    bad_distance = map.local_maps()[kBad].distance;
  }
  // A byte among the record's keypoints: its frame and distance stay readable, its CRC fails.
  flip_byte(dir / "local_maps.bin", record_offset(dir / "local_maps.bin", kBad) + 8 + 120);

  const Map map = Map::open(dir);  // opening reads the index only, so it succeeds
  test::FakeRobot robot(kStraight);
  const Aligner aligner = make_aligner(config, test::build_registry());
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
  ASSERT_FALSE(steps.empty());
  // It drove by the good local maps up to the bad one, then stopped.
  double furthest = 0.0;
  bool moved = false;
  for (const TelemetryRecord& step : steps) {
    furthest = std::max(furthest, step.distance);
    moved = moved || step.command.linear > 0.0;
  }
  EXPECT_TRUE(moved);
  EXPECT_GT(furthest, bad_distance - 0.2);
  EXPECT_LT(furthest, bad_distance + 0.2);
  EXPECT_EQ(robot.last_command().linear, 0.0) << "the robot's last command must be zero";
  EXPECT_EQ(robot.last_command().angular, 0.0);
  // bearnav map info checks everything up front and refuses the map naming the same record.
  try {
    Map::load(dir);
    ADD_FAILURE() << "Map::load accepted the corrupt map";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("record " + std::to_string(kBad) + " "),
              std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace bearnav
