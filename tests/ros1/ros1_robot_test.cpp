#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <thread>
#include <vector>

#include "bearnav/map.hpp"
#include "test_robot.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;

int free_loopback_port() {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(s, reinterpret_cast<sockaddr*>(&address), sizeof address);
  socklen_t length = sizeof address;
  getsockname(s, reinterpret_cast<sockaddr*>(&address), &length);
  close(s);
  return ntohs(address.sin_port);
}

bool port_open(int port) {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool open = connect(s, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  close(s);
  return open;
}

// A rosmaster on a free loopback port, with ROS_MASTER_URI and ROS_IP set for this process and
// its children.
class LoopbackRos {
 public:
  LoopbackRos() : port_(free_loopback_port()) {
    const std::string uri = "http://127.0.0.1:" + std::to_string(port_);
    setenv("ROS_MASTER_URI", uri.c_str(), 1);
    setenv("ROS_IP", "127.0.0.1", 1);
    setenv("ROS_HOME", home_.path().c_str(), 1);
    master_.emplace(
        std::vector<std::string>{BEARNAV_ROSMASTER, "--core", "-p", std::to_string(port_)});
    for (int i = 0; i < 100 && !port_open(port_); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  bool up() const { return port_open(port_); }
  const fs::path& dir() const { return home_.path(); }

 private:
  int port_;
  test::TempDir home_;
  std::optional<test::ChildProcess> master_;
};

fs::path config(const fs::path& dir, bool debug = false) {
  return test::write_test_robot_config(dir, "ros1", nlohmann::json::object(), debug);
}

// A teach over the test robot's straight run; returns the map folder.
fs::path teach(const LoopbackRos& ros) {
  const fs::path result = ros.dir() / "teach.txt";
  test::ChildProcess robot({BEARNAV_ROS1_TEST_ROBOT, "teach", "0", "2.5", result.string()});
  std::string output;
  const fs::path map = ros.dir() / "map";
  EXPECT_EQ(test::run_command(test::bearnav_command("teach --config " + config(ros.dir()).string() +
                                                    " --map " + map.string()),
                              &output),
            0)
      << output;
  return map;
}

TEST(Ros1Robot, TeachesAndRepeatsOverLoopback) {
  LoopbackRos ros;
  ASSERT_TRUE(ros.up()) << "rosmaster did not come up";
  const fs::path map_dir = teach(ros);
  const Map map = Map::load(map_dir);
  EXPECT_TRUE(map.manifest().complete);
  EXPECT_GT(map.length(), 0.5);
  EXPECT_GE(map.local_maps().size(), 3u);
  EXPECT_EQ(map.manifest().robot.value("name", ""), "ros1");

  // The repeat starts turned 0.1 rad left; the visual correction turns it back.
  const fs::path result = ros.dir() / "repeat.txt";
  std::string output;
  {
    test::ChildProcess robot({BEARNAV_ROS1_TEST_ROBOT, "repeat", "0.1", "0", result.string()});
    ASSERT_EQ(test::run_command(
                  test::bearnav_command("repeat --config " + config(ros.dir(), true).string() +
                                        " --map " + map_dir.string()),
                  &output),
              0)
        << output;
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
  }
  const auto robot = test::TestRobotReport::read(result);
  std::cout << "ros1 repeat from 0.1 rad: heading at the end " << robot.theta << " rad, " << robot.x
            << " m of " << map.length() << " m, " << robot.commands << " commands; "
            << "debug: " << robot.votes << " votes (" << robot.conclusive_votes << " conclusive), "
            << robot.pictures << " match pictures\n";
  EXPECT_GT(robot.commands, 10);
  EXPECT_EQ(robot.linear, 0.0) << "the robot's last command was not a stop";
  EXPECT_LT(std::abs(robot.theta), 0.05) << output;
  EXPECT_NEAR(robot.x, map.length(), 0.25);
  // The debug topics, switched on for this repeat.
  EXPECT_GT(robot.votes, 5);
  EXPECT_GT(robot.conclusive_votes, 5);
  EXPECT_GT(robot.pictures, 0);
}

TEST(Ros1Robot, SilentOdometryStopsTheRobotWithAnError) {
  LoopbackRos ros;
  ASSERT_TRUE(ros.up()) << "rosmaster did not come up";
  const fs::path map_dir = teach(ros);
  const fs::path result = ros.dir() / "silent.txt";
  std::string output;
  {
    test::ChildProcess robot(
        {BEARNAV_ROS1_TEST_ROBOT, "silent-odometry", "0", "0", result.string()});
    EXPECT_NE(
        test::run_command(test::bearnav_command("repeat --config " + config(ros.dir()).string() +
                                                " --map " + map_dir.string()),
                          &output),
        0);
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
  }
  std::cout << "silent odometry: " << output;
  EXPECT_NE(output.find("odom"), std::string::npos) << output;
  const auto robot = test::TestRobotReport::read(result);
  EXPECT_GT(robot.commands, 0);
  EXPECT_EQ(robot.linear, 0.0) << "the robot's last command was not a stop";
  EXPECT_EQ(robot.angular, 0.0);
}

TEST(Ros1Robot, NoMasterIsOneLine) {
  setenv("ROS_MASTER_URI", ("http://127.0.0.1:" + std::to_string(free_loopback_port())).c_str(), 1);
  setenv("ROS_IP", "127.0.0.1", 1);
  test::TempDir dir;
  std::string output;
  EXPECT_NE(
      test::run_command(test::bearnav_command("teach --config " + config(dir.path()).string() +
                                              " --map " + (dir.path() / "map").string()),
                        &output),
      0);
  EXPECT_NE(output.find("no ROS master at http://127.0.0.1:"), std::string::npos) << output;
}

}  // namespace
}  // namespace bearnav
