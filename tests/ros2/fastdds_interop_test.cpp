// bearnav's ros2 backend (Cyclone DDS) teaches and repeats a route with a robot
// built on eProsima Fast DDS, the default ROS 2 middleware, whose messages are
// serialized by hand from the .msg files (fastdds_messages.hpp): a wrong name,
// type, field or QoS on either side fails here. Both stay on loopback: Cyclone
// pinned to lo, Fast DDS with one UDPv4 transport on 127.0.0.1.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <thread>

#include "bearnav/map.hpp"
#include "cyclone_loopback.hpp"
#include "test_robot.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;

// Its own domain: no other ros2 test (81-93) sees this one's traffic.
constexpr int kDomain = 94;

fs::path config(const fs::path& dir, bool debug = false) {
  return test::write_test_robot_config(dir, "ros2", {{"domain_id", kDomain}}, debug);
}

test::ChildProcess fastdds_robot(const char* mode, const char* heading, const char* teach_s,
                                 const fs::path& result) {
  return test::ChildProcess({BEARNAV_FASTDDS_TEST_ROBOT, mode, std::to_string(kDomain), heading,
                             teach_s, result.string()});
}

TEST(Ros2FastDds, TeachesAndRepeatsWithAFastDdsRobot) {
  // Inherited by the bearnav processes, created before any of them.
  setenv("CYCLONEDDS_URI", test::kCycloneLoopbackConfig, 1);
  test::TempDir dir;
  const fs::path map_dir = dir.path() / "map";
  std::string output;
  {
    auto robot = fastdds_robot("teach", "0", "2.5", dir.path() / "teach.txt");
    ASSERT_EQ(
        test::run_command(test::bearnav_command("teach --config " + config(dir.path()).string() +
                                                " --map " + map_dir.string()),
                          &output),
        0)
        << output;
  }
  const Map map = Map::load(map_dir);
  EXPECT_TRUE(map.manifest().complete);
  EXPECT_GT(map.length(), 0.5) << "the Fast DDS operator's teleop did not drive the teach";
  EXPECT_GE(map.local_maps().size(), 3u) << "too few camera frames arrived from Fast DDS";
  EXPECT_EQ(map.manifest().robot.value("name", ""), "ros2");

  // The repeat starts turned 0.1 rad left; the visual correction turns it back.
  const fs::path result = dir.path() / "repeat.txt";
  {
    auto robot = fastdds_robot("repeat", "0.1", "0", result);
    ASSERT_EQ(test::run_command(
                  test::bearnav_command("repeat --config " + config(dir.path(), true).string() +
                                        " --map " + map_dir.string()),
                  &output),
              0)
        << output;
    // Long enough for the robot to write what it saw last. Had Fast DDS taken Cyclone's
    // disposes, bearnav's writer would be gone for it by then; it keeps it until the lease ends.
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
  }
  const auto robot = test::TestRobotReport::read(result);
  double writer_gone_after = -1;
  std::ifstream(result.string() + ".writer_gone") >> writer_gone_after;
  std::cout << "ros2 (Cyclone) with a Fast DDS robot, repeat from 0.1 rad: heading at the end "
            << robot.theta << " rad, " << robot.x << " m of " << map.length() << " m, "
            << robot.commands << " commands; debug: " << robot.votes << " votes ("
            << robot.conclusive_votes << " conclusive), " << robot.pictures
            << " match pictures; bearnav's cmd_vel writer "
            << (writer_gone_after < 0
                    ? std::string("still matched for Fast DDS 0.4 s after bearnav exited")
                    : "gone for Fast DDS after " + std::to_string(writer_gone_after) + " s")
            << "\n";
  EXPECT_GT(robot.commands, 10);
  EXPECT_EQ(robot.linear, 0.0) << "the robot's last command was not a stop";
  EXPECT_EQ(robot.angular, 0.0);
  EXPECT_LT(std::abs(robot.theta), 0.05) << output;
  EXPECT_NEAR(robot.x, map.length(), 0.25);
  // The debug topics, switched on for this repeat, read by Fast DDS.
  EXPECT_GT(robot.votes, 5);
  EXPECT_GT(robot.conclusive_votes, 5);
  EXPECT_GT(robot.pictures, 0);
}

}  // namespace
}  // namespace bearnav
