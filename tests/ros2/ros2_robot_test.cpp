// The ros2 robot plugin against a peer that plays a ROS 2 robot with the Cyclone C API, on
// loopback only, each test on its own DDS domain.
#include <dds/dds.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bearnav/error.hpp"
#include "bearnav/observer.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/robot.hpp"
#include "cyclone_loopback.hpp"
#include "geometry_msgs.h"
#include "nav_msgs.h"
#include "sensor_msgs.h"
#include "std_msgs.h"
#include "test_support.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using bearnav::RobotBackend;

// Every wait in these tests gives up after this long.
constexpr double kWaitSeconds = 3.0;

double since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double percentile(std::vector<double> values, double fraction) {
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(fraction * (values.size() - 1))];
}

bool wait_for(const std::function<bool()>& done) {
  const auto start = Clock::now();
  while (!done()) {
    if (since(start) > kWaitSeconds) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return true;
}

// Advances the robot until `done` holds; false after kWaitSeconds.
bool advance_until(RobotBackend& robot, const std::function<bool()>& done) {
  return wait_for([&] {
    robot.advance(0.01);
    return done();
  });
}

// Set once this process has DDS state, which a forked child must not inherit.
bool dds_used_in_this_process = false;

// A ROS 2 robot as rmw_cyclonedds shows it: rclcpp QoS profiles, XCDR1, no type information.
class RobotPeer {
 public:
  explicit RobotPeer(int domain) : participant_(dds_create_participant(domain, nullptr, nullptr)) {
    dds_used_in_this_process = true;
    if (participant_ < 0)
      throw std::runtime_error(std::string("peer participant: ") + dds_strretcode(participant_));
  }
  ~RobotPeer() { dds_delete(participant_); }

  dds_entity_t writer(const dds_topic_descriptor_t& type, const char* topic, bool reliable) {
    const dds_entity_t created = dds_create_writer(participant_, make_topic(type, topic),
                                                   qos(reliable).get(), nullptr);
    if (created < 0) throw std::runtime_error(std::string("peer writer on ") + topic);
    return created;
  }
  dds_entity_t reader(const dds_topic_descriptor_t& type, const char* topic) {
    const dds_entity_t created =
        dds_create_reader(participant_, make_topic(type, topic), qos(true).get(), nullptr);
    if (created < 0) throw std::runtime_error(std::string("peer reader on ") + topic);
    return created;
  }
  // Builtin-topic readers: what this domain knows about everyone's endpoints.
  dds_entity_t endpoint_reader(dds_entity_t builtin_topic) {
    return dds_create_reader(participant_, builtin_topic, nullptr, nullptr);
  }

 private:
  struct QosDeleter {
    void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
  };
  static std::unique_ptr<dds_qos_t, QosDeleter> qos(bool reliable) {
    std::unique_ptr<dds_qos_t, QosDeleter> q(dds_create_qos());
    dds_qset_reliability(q.get(), reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                         DDS_MSECS(100));
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, reliable ? 10 : 5);
    const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(q.get(), 1, &xcdr1);
    return q;
  }
  dds_entity_t make_topic(const dds_topic_descriptor_t& type, const char* topic) {
    const dds_entity_t created = dds_create_topic(participant_, &type, topic, nullptr, nullptr);
    if (created < 0) throw std::runtime_error(std::string("peer topic ") + topic);
    return created;
  }
  dds_entity_t participant_;
};

bool matched_reader(dds_entity_t writer) {
  dds_publication_matched_status_t status;
  return dds_get_publication_matched_status(writer, &status) == DDS_RETCODE_OK &&
         status.current_count > 0;
}

bool matched_writer(dds_entity_t reader) {
  dds_subscription_matched_status_t status;
  return dds_get_subscription_matched_status(reader, &status) == DDS_RETCODE_OK &&
         status.current_count > 0;
}

// Takes one Twist from `reader` if one is waiting.
bool take_twist(dds_entity_t reader, geometry_msgs_msg_dds__Twist_* twist) {
  void* samples[1] = {twist};
  dds_sample_info_t info;
  return dds_take(reader, samples, &info, 1, 1) == 1 && info.valid_data;
}

nav_msgs_msg_dds__Odometry_ odometry_message(double x, double y, double yaw, double stamp) {
  nav_msgs_msg_dds__Odometry_ message{};
  message.header.stamp.sec = static_cast<int32_t>(std::floor(stamp));
  message.header.stamp.nanosec = static_cast<uint32_t>(std::lround((stamp - std::floor(stamp)) * 1e9));
  message.header.frame_id = const_cast<char*>("odom");
  message.child_frame_id = const_cast<char*>("base_link");
  message.pose.pose.position.x = x;
  message.pose.pose.position.y = y;
  message.pose.pose.orientation.z = std::sin(yaw / 2);
  message.pose.pose.orientation.w = std::cos(yaw / 2);
  return message;
}

// An Image message over `pixels` (kept alive by the caller), rows `step` bytes apart.
sensor_msgs_msg_dds__Image_ image_message(int width, int height, const char* encoding,
                                          std::vector<uint8_t>& pixels, uint32_t step) {
  sensor_msgs_msg_dds__Image_ message{};
  message.header.frame_id = const_cast<char*>("camera");
  message.width = static_cast<uint32_t>(width);
  message.height = static_cast<uint32_t>(height);
  message.encoding = const_cast<char*>(encoding);
  message.step = step;
  message.data._buffer = pixels.data();
  message.data._length = message.data._maximum = static_cast<uint32_t>(pixels.size());
  return message;
}

class Ros2Robot : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      bearnav::test::build_registry().find("ros2", bearnav::PluginKind::Robot);
    } catch (const bearnav::Error& e) {
      GTEST_SKIP() << "the ros2 robot plugin was not built: " << e.what();
    }
    // Before any participant exists, so that no socket leaves loopback.
    setenv("CYCLONEDDS_URI", bearnav::test::kCycloneLoopbackConfig, 1);
  }

  static std::shared_ptr<RobotBackend> make_robot(nlohmann::json params) {
    dds_used_in_this_process = true;
    return bearnav::test::build_registry().create_as<RobotBackend>(
        "ros2", bearnav::PluginKind::Robot, params);
  }
};

TEST_F(Ros2Robot, BadParametersAreParamErrorsNamingTheKey) {
  const std::vector<std::pair<nlohmann::json, std::string>> cases = {
      {{{"domain_id", 300}}, "/domain_id"},
      {{{"namespace", "robot1"}}, "/namespace"},
      {{{"topics", {{"odometry", "odom"}}}}, "/topics/odometry"},
      {{{"topics", {{"image", "/camera//image"}}}}, "/topics/image"},
      {{{"topics", {{"cmd_vel", ""}}}}, "/topics/cmd_vel"},
      {{{"topics", {{"teach_stop", "/2fast"}}}}, "/topics/teach_stop"},
      {{{"topics", {{"operator_cmd_vel", "/cmd_vel"}}}}, "/topics/operator_cmd_vel"},
      {{{"image_qos", "fast"}}, "/image_qos"},
      {{{"camera", {{"width", 0}}}}, "/camera/width"},
      {{{"camera", {{"hfov_deg", "wide"}}}}, "/camera/hfov_deg"},
      {{{"operator_timeout", 0}}, "/operator_timeout"},
      {{{"distance_deadband", -0.1}}, "/distance_deadband"},
      {{{"topic", {{"image", "/camera"}}}}, "/topic"},
  };
  for (const auto& [params, pointer] : cases) {
    try {
      make_robot(params);
      ADD_FAILURE() << params.dump() << " was accepted";
    } catch (const bearnav::ParamError& e) {
      EXPECT_EQ(e.pointer(), pointer) << params.dump() << ": " << e.what();
    }
  }
}

TEST_F(Ros2Robot, EndpointsUseRosTopicNamesTypesAndQos) {
  RobotPeer peer(81);
  const dds_entity_t publications = peer.endpoint_reader(DDS_BUILTIN_TOPIC_DCPSPUBLICATION);
  const dds_entity_t subscriptions = peer.endpoint_reader(DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION);
  const auto robot = make_robot({{"domain_id", 81}, {"namespace", "/robot1"}});
  const auto reliable_images =
      make_robot({{"domain_id", 81}, {"namespace", "/robot2"}, {"image_qos", "reliable"}});

  struct Expected {
    const char* topic;
    const char* type;
    dds_reliability_kind_t reliability;
    int32_t depth;
    bool seen = false;
  };
  std::vector<Expected> expected = {
      {"rt/robot1/cmd_vel", "geometry_msgs::msg::dds_::Twist_", DDS_RELIABILITY_RELIABLE, 10},
      {"rt/robot1/camera/image_raw", "sensor_msgs::msg::dds_::Image_",
       DDS_RELIABILITY_BEST_EFFORT, 5},
      {"rt/robot1/odom", "nav_msgs::msg::dds_::Odometry_", DDS_RELIABILITY_RELIABLE, 10},
      {"rt/robot1/joy_cmd_vel", "geometry_msgs::msg::dds_::Twist_", DDS_RELIABILITY_RELIABLE, 10},
      {"rt/robot1/teach_stop", "std_msgs::msg::dds_::Bool_", DDS_RELIABILITY_RELIABLE, 10},
      {"rt/robot2/camera/image_raw", "sensor_msgs::msg::dds_::Image_", DDS_RELIABILITY_RELIABLE,
       10},
  };
  const auto check_endpoints = [&](dds_entity_t reader) -> bool {
    void* samples[32] = {};
    dds_sample_info_t infos[32];
    const int n = dds_read(reader, samples, infos, 32, 32);
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* endpoint = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      for (auto& want : expected) {
        if (want.seen || endpoint->topic_name != std::string(want.topic)) continue;
        want.seen = true;
        EXPECT_EQ(std::string(endpoint->type_name), want.type) << want.topic;
        dds_reliability_kind_t reliability = DDS_RELIABILITY_BEST_EFFORT;
        dds_duration_t blocking = 0;
        dds_history_kind_t history = DDS_HISTORY_KEEP_ALL;
        int32_t depth = 0;
        EXPECT_TRUE(dds_qget_reliability(endpoint->qos, &reliability, &blocking) &&
                    dds_qget_history(endpoint->qos, &history, &depth))
            << want.topic;
        EXPECT_EQ(reliability, want.reliability) << want.topic;
        EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST) << want.topic;
        EXPECT_EQ(depth, want.depth) << want.topic;
        uint32_t representations = 0;
        dds_data_representation_id_t* ids = nullptr;
        EXPECT_TRUE(dds_qget_data_representation(endpoint->qos, &representations, &ids));
        EXPECT_EQ(representations, 1u) << want.topic;
        if (representations > 0) EXPECT_EQ(ids[0], DDS_DATA_REPRESENTATION_XCDR1) << want.topic;
        dds_free(ids);
      }
    }
    if (n > 0) dds_return_loan(reader, samples, n);
    return std::all_of(expected.begin(), expected.end(), [](const Expected& e) { return e.seen; });
  };
  EXPECT_TRUE(wait_for([&] {
    const bool all_published = check_endpoints(publications);
    return check_endpoints(subscriptions) || all_published;
  }));
  for (const auto& want : expected) EXPECT_TRUE(want.seen) << "no endpoint on " << want.topic;
}

TEST_F(Ros2Robot, ReceivesOdometryPoseAndStamp) {
  RobotPeer peer(82);
  const dds_entity_t odom = peer.writer(nav_msgs_msg_dds__Odometry__desc, "rt/odom", true);
  const auto created = Clock::now();
  const auto robot = make_robot({{"domain_id", 82}});
  ASSERT_TRUE(wait_for([&] { return matched_reader(odom); }));
  const double matched_ms = since(created) * 1e3;

  EXPECT_FALSE(robot->odometry().has_value()) << "no odometry before the first message";
  const auto first = odometry_message(1.5, -2.0, 0.75, 12.5);
  ASSERT_EQ(dds_write(odom, &first), DDS_RETCODE_OK);
  ASSERT_TRUE(advance_until(*robot, [&] { return robot->odometry().has_value(); }));
  const double first_sample_ms = since(created) * 1e3;
  bearnav::Odometry odometry = *robot->odometry();
  EXPECT_NEAR(odometry.pose.x, 1.5, 1e-12);
  EXPECT_NEAR(odometry.pose.y, -2.0, 1e-12);
  EXPECT_NEAR(odometry.pose.theta, 0.75, 1e-12);
  // Stamps are receipt times on the backend's own clock, not the sender's header stamp, so that
  // ages compare like with like whatever the robot's clock says.
  EXPECT_GT(odometry.stamp, 0.0);
  EXPECT_LE(odometry.stamp, robot->now());
  EXPECT_LT(robot->now() - odometry.stamp, 1.0);
  EXPECT_EQ(odometry.distance, 0.0);

  const auto second = odometry_message(2.5, -2.0, -3.0, 13.0);
  ASSERT_EQ(dds_write(odom, &second), DDS_RETCODE_OK);
  ASSERT_TRUE(advance_until(*robot, [&] { return robot->odometry().value_or(bearnav::Odometry{}).pose.x == 2.5; }));
  odometry = *robot->odometry();
  EXPECT_NEAR(odometry.pose.theta, -3.0, 1e-12);
  EXPECT_NEAR(odometry.distance, 1.0, 1e-12);
  EXPECT_FALSE(robot->simulated());
  std::printf("[ros2] plugin created -> odom writer matched %.2f ms, -> first odometry %.2f ms\n",
              matched_ms, first_sample_ms);
}

TEST_F(Ros2Robot, DistanceAccumulatesAlongThePathAndNotWithJitter) {
  RobotPeer peer(83);
  const dds_entity_t odom = peer.writer(nav_msgs_msg_dds__Odometry__desc, "rt/odom", true);
  const auto robot = make_robot({{"domain_id", 83}, {"distance_deadband", 0.01}});
  ASSERT_TRUE(wait_for([&] { return matched_reader(odom); }));
  double stamp = 1.0;
  // Each pose is written and seen by the robot before the next, so none is lost to KEEP_LAST.
  const auto drive_to = [&](double x, double y) {
    stamp += 0.01;
    const auto message = odometry_message(x, y, 0.0, stamp);
    ASSERT_EQ(dds_write(odom, &message), DDS_RETCODE_OK);
    ASSERT_TRUE(advance_until(*robot, [&] {
      const auto seen = robot->odometry();
      return seen && seen->pose.x == x && seen->pose.y == y;
    }));
  };

  // A half circle of radius 1 m in 5 mm steps, slower than the deadband per sample.
  const int arc_steps = 628;
  for (int i = 0; i <= arc_steps; ++i) {
    const double angle = M_PI * i / arc_steps;
    drive_to(std::sin(angle), 1.0 - std::cos(angle));
  }
  const double after_arc = robot->odometry().value_or(bearnav::Odometry{}).distance;
  EXPECT_NEAR(after_arc, M_PI, 0.011);

  // Standing still at (0, 2) with +-4 mm of odometry noise.
  std::mt19937 random(7);
  std::uniform_real_distribution<double> noise(-0.004, 0.004);
  double naive_sum = 0.0;
  double last_x = 0.0, last_y = 2.0;
  for (int i = 0; i < 300; ++i) {
    const double x = noise(random), y = 2.0 + noise(random);
    naive_sum += std::hypot(x - last_x, y - last_y);
    last_x = x;
    last_y = y;
    drive_to(x, y);
  }
  const double after_jitter = robot->odometry().value_or(bearnav::Odometry{}).distance;
  EXPECT_EQ(after_jitter, after_arc);
  EXPECT_GT(naive_sum, 0.5);  // what summing every increment would have made of standing still

  for (int i = 1; i <= 50; ++i) drive_to(-0.01 * i, 2.0);
  EXPECT_NEAR(robot->odometry().value_or(bearnav::Odometry{}).distance - after_arc, 0.5, 0.011);
  std::printf("[ros2] half circle pi m -> %.4f m; 300 jitter samples (naive sum %.3f m) -> +%.4f m\n",
              after_arc, naive_sum, after_jitter - after_arc);
}

TEST_F(Ros2Robot, ReceivesImagesInEachEncoding) {
  RobotPeer peer(84);
  const dds_entity_t camera =
      peer.writer(sensor_msgs_msg_dds__Image__desc, "rt/camera/image_raw", false);
  const int width = 64, height = 48;
  const auto robot = make_robot(
      {{"domain_id", 84}, {"camera", {{"width", width}, {"height", height}, {"hfov_deg", 70.0}}}});
  ASSERT_TRUE(wait_for([&] { return matched_reader(camera); }));
  EXPECT_TRUE(robot->camera_frame().image.empty());
  EXPECT_EQ(robot->camera_info().width, width);
  EXPECT_NEAR(robot->camera_info().horizontal_fov_rad, 70.0 * M_PI / 180.0, 1e-12);

  struct Case {
    const char* encoding;
    int channels;
    uint32_t padding;  // bytes after each row, as some drivers align rows
  };
  for (const Case& c : {Case{"mono8", 1, 8}, Case{"rgb8", 3, 0}, Case{"bgr8", 3, 4}}) {
    const uint32_t step = width * c.channels + c.padding;
    std::vector<uint8_t> pixels(step * height, 0xEE);
    cv::Mat expected(height, width, c.channels == 1 ? CV_8UC1 : CV_8UC3);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        uint8_t* px = &pixels[y * step + x * c.channels];
        if (c.channels == 1) {
          px[0] = static_cast<uint8_t>(x * 3 + y * 5);
          expected.at<uint8_t>(y, x) = px[0];
        } else {
          const cv::Vec3b bgr(static_cast<uint8_t>(100 + c.padding), static_cast<uint8_t>(y),
                              static_cast<uint8_t>(x));
          const bool rgb = std::string(c.encoding) == "rgb8";
          for (int k = 0; k < 3; ++k) px[k] = bgr[rgb ? 2 - k : k];
          expected.at<cv::Vec3b>(y, x) = bgr;
        }
      }
    const auto message = image_message(width, height, c.encoding, pixels, step);
    ASSERT_EQ(dds_write(camera, &message), DDS_RETCODE_OK);
    ASSERT_TRUE(advance_until(*robot, [&] {
      const cv::Mat image = robot->camera_frame().image;
      return image.type() == expected.type() && image.size() == expected.size();
    })) << c.encoding;
    const cv::Mat image = robot->camera_frame().image;
    EXPECT_EQ(cv::norm(image, expected, cv::NORM_INF), 0.0) << c.encoding;
  }
}

TEST_F(Ros2Robot, FramesThatDoNotFitTheCameraAreClearErrors) {
  RobotPeer peer(85);
  const dds_entity_t camera =
      peer.writer(sensor_msgs_msg_dds__Image__desc, "rt/camera/image_raw", false);
  const auto robot =
      make_robot({{"domain_id", 85}, {"camera", {{"width", 64}, {"height", 48}, {"hfov_deg", 60}}}});
  ASSERT_TRUE(wait_for([&] { return matched_reader(camera); }));

  const auto error_for = [&](int width, int height, const char* encoding, std::size_t bytes) {
    std::vector<uint8_t> pixels(bytes, 0);
    const auto message = image_message(width, height, encoding, pixels, width);
    if (dds_write(camera, &message) != DDS_RETCODE_OK) return std::string("write failed");
    try {
      advance_until(*robot, [] { return false; });
      return std::string("no error");
    } catch (const bearnav::Error& e) {
      return std::string(e.what());
    }
  };
  const std::string wrong_size = error_for(32, 24, "mono8", 32 * 24);
  EXPECT_NE(wrong_size.find("32x24"), std::string::npos) << wrong_size;
  EXPECT_NE(wrong_size.find("64x48"), std::string::npos) << wrong_size;
  EXPECT_NE(wrong_size.find("on /camera/image_raw"), std::string::npos) << wrong_size;
  const std::string wrong_encoding = error_for(64, 48, "yuv422", 64 * 48 * 2);
  EXPECT_NE(wrong_encoding.find("yuv422"), std::string::npos) << wrong_encoding;
  const std::string truncated = error_for(64, 48, "mono8", 64 * 40);
  EXPECT_NE(truncated.find("3072 data bytes"), std::string::npos) << truncated;
}

TEST_F(Ros2Robot, StreamsVgaFramesAt30Hz) {
  RobotPeer peer(86);
  const dds_entity_t camera =
      peer.writer(sensor_msgs_msg_dds__Image__desc, "rt/camera/image_raw", false);
  const auto robot = make_robot({{"domain_id", 86}});  // 640x480 by default
  ASSERT_TRUE(wait_for([&] { return matched_reader(camera); }));
  std::vector<uint8_t> pixels(640 * 480);
  std::vector<double> latency_ms;
  for (int frame = 1; frame <= 30; ++frame) {
    const auto period_start = Clock::now();
    std::fill(pixels.begin(), pixels.end(), static_cast<uint8_t>(frame));
    const auto message = image_message(640, 480, "mono8", pixels, 640);
    ASSERT_EQ(dds_write(camera, &message), DDS_RETCODE_OK);
    ASSERT_TRUE(advance_until(*robot, [&] {
      const cv::Mat image = robot->camera_frame().image;
      return !image.empty() && image.at<uint8_t>(479, 639) == frame;
    })) << "frame " << frame;
    latency_ms.push_back(since(period_start) * 1e3);
    std::this_thread::sleep_until(period_start + std::chrono::microseconds(33333));
  }
  std::printf("[ros2] 640x480 mono8 at 30 Hz, write -> camera_frame().image: p50 %.2f ms, max %.2f ms\n",
              percentile(latency_ms, 0.5), percentile(latency_ms, 1.0));
}

TEST_F(Ros2Robot, CommandVelocityArrivesAsTwistOnCmdVel) {
  RobotPeer peer(87);
  const dds_entity_t cmd_vel = peer.reader(geometry_msgs_msg_dds__Twist__desc, "rt/cmd_vel");
  const auto robot = make_robot({{"domain_id", 87}});
  ASSERT_TRUE(wait_for([&] { return matched_writer(cmd_vel); }));

  robot->command_velocity({0.4, -0.3});
  geometry_msgs_msg_dds__Twist_ twist{};
  ASSERT_TRUE(wait_for([&] { return take_twist(cmd_vel, &twist); }));
  EXPECT_EQ(twist.linear.x, 0.4);
  EXPECT_EQ(twist.angular.z, -0.3);
  EXPECT_EQ(twist.linear.y, 0.0);
  EXPECT_EQ(twist.linear.z, 0.0);
  EXPECT_EQ(twist.angular.x, 0.0);
  EXPECT_EQ(twist.angular.y, 0.0);
  EXPECT_THROW(robot->command_velocity({NAN, 0.0}), bearnav::Error);

  // 100 Hz, as a control loop would send them; each command must arrive, in order.
  std::vector<double> latency_ms;
  for (int i = 1; i <= 100; ++i) {
    const auto sent = Clock::now();
    robot->command_velocity({0.01 * i, 0.0});
    ASSERT_TRUE(wait_for([&] { return take_twist(cmd_vel, &twist); })) << "command " << i;
    latency_ms.push_back(since(sent) * 1e3);
    EXPECT_EQ(twist.linear.x, 0.01 * i);
    std::this_thread::sleep_until(sent + std::chrono::milliseconds(10));
  }
  std::printf("[ros2] cmd_vel Twist at 100 Hz, command_velocity() -> peer: p50 %.3f ms, p99 %.3f ms\n",
              percentile(latency_ms, 0.5), percentile(latency_ms, 0.99));
}

TEST_F(Ros2Robot, OperatorCommandFollowsTeleopTimesOutAndStopsOnTeachStop) {
  RobotPeer peer(88);
  const dds_entity_t teleop = peer.writer(geometry_msgs_msg_dds__Twist__desc, "rt/joy_cmd_vel", true);
  const dds_entity_t stop = peer.writer(std_msgs_msg_dds__Bool__desc, "rt/teach_stop", true);
  const auto robot = make_robot({{"domain_id", 88}, {"operator_timeout", 0.2}});
  ASSERT_TRUE(wait_for([&] { return matched_reader(teleop) && matched_reader(stop); }));

  auto command = robot->operator_command();
  ASSERT_TRUE(command.has_value());
  EXPECT_EQ(command->velocity.linear, 0.0);
  EXPECT_FALSE(command->finished);

  geometry_msgs_msg_dds__Twist_ twist{};
  twist.linear.x = 0.5;
  twist.angular.z = 0.2;
  ASSERT_EQ(dds_write(teleop, &twist), DDS_RETCODE_OK);
  ASSERT_TRUE(advance_until(*robot, [&] { return robot->operator_command()->velocity.linear == 0.5; }));
  const auto heard = Clock::now();
  EXPECT_EQ(robot->operator_command()->velocity.angular, 0.2);
  // The operator let go: after operator_timeout the command is zero, not the last twist.
  ASSERT_TRUE(advance_until(*robot, [&] { return robot->operator_command()->velocity.linear == 0.0; }));
  const double zero_after = since(heard);
  EXPECT_GT(zero_after, 0.19);
  EXPECT_LT(zero_after, 0.5);
  EXPECT_EQ(robot->operator_command()->velocity.angular, 0.0);

  std_msgs_msg_dds__Bool_ flag{false};
  ASSERT_EQ(dds_write(stop, &flag), DDS_RETCODE_OK);
  for (int i = 0; i < 20; ++i) robot->advance(0.01);
  EXPECT_FALSE(robot->operator_command()->finished);
  flag.data = true;
  ASSERT_EQ(dds_write(stop, &flag), DDS_RETCODE_OK);
  ASSERT_TRUE(advance_until(*robot, [&] { return robot->operator_command()->finished; }));

  const auto no_operator =
      make_robot({{"domain_id", 88}, {"topics", {{"operator_cmd_vel", ""}}}});
  EXPECT_FALSE(no_operator->operator_command().has_value());
}

// Calls `ask` and advances the robot until `done`, asking again every `retry_s` seconds; false
// after kWaitSeconds. For samples that may be lost: before discovery, or BEST_EFFORT.
bool ask_until(RobotBackend& robot, const std::function<void()>& ask,
               const std::function<bool()>& done, double retry_s) {
  const auto start = Clock::now();
  while (since(start) < kWaitSeconds) {
    ask();
    const auto asked = Clock::now();
    while (since(asked) < retry_s) {
      robot.advance(0.001);
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  return false;
}

// The peer of the cross-process test: echoes each cmd_vel twist back as odometry (x = linear.x),
// publishes a 640x480 frame of grey level 77 on a twist with angular.z == 2 and exits on one with
// angular.z == -1. Returns the child's exit status.
int run_echo_robot(int domain) {
  RobotPeer peer(domain);
  const dds_entity_t cmd_vel = peer.reader(geometry_msgs_msg_dds__Twist__desc, "rt/cmd_vel");
  const dds_entity_t odom = peer.writer(nav_msgs_msg_dds__Odometry__desc, "rt/odom", true);
  const dds_entity_t camera =
      peer.writer(sensor_msgs_msg_dds__Image__desc, "rt/camera/image_raw", false);
  const dds_entity_t waitset = dds_create_waitset(DDS_CYCLONEDDS_HANDLE);
  dds_set_status_mask(cmd_vel, DDS_DATA_AVAILABLE_STATUS);
  dds_waitset_attach(waitset, cmd_vel, 0);
  std::vector<uint8_t> pixels(640 * 480, 77);
  const auto start = Clock::now();
  double stamp = 0.0;
  while (since(start) < 4 * kWaitSeconds) {
    dds_waitset_wait(waitset, nullptr, 0, DDS_MSECS(50));
    geometry_msgs_msg_dds__Twist_ twist{};
    while (take_twist(cmd_vel, &twist)) {
      if (twist.angular.z == -1.0) return 0;
      if (twist.angular.z == 2.0) {
        const auto frame = image_message(640, 480, "mono8", pixels, 640);
        if (dds_write(camera, &frame) != DDS_RETCODE_OK) return 2;
        continue;
      }
      stamp += 1.0;
      const auto echo = odometry_message(twist.linear.x, 0.0, 0.0, stamp);
      if (dds_write(odom, &echo) != DDS_RETCODE_OK) return 3;
    }
  }
  return 4;
}

// Unlike the tests above, whose peer shares the plugin's process (where Cyclone delivers
// locally), this one puts the robot in another process, so discovery and every sample cross
// the loopback interface as RTPS.
TEST_F(Ros2Robot, TalksToARobotInAnotherProcessOverLoopback) {
  if (dds_used_in_this_process)
    GTEST_SKIP() << "needs a process without DDS state; run it alone (ctest does)";
  const int domain = 89;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) _exit(run_echo_robot(domain));
  const auto reap = [&] {
    int status = 0;
    const bool exited = wait_for([&] { return waitpid(child, &status, WNOHANG) == child; });
    if (!exited) {
      kill(child, SIGKILL);
      waitpid(child, &status, 0);
    }
    return exited && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };

  const auto created = Clock::now();
  const auto robot = make_robot({{"domain_id", domain}});
  // Commands sent before discovery completes are lost (VOLATILE), so repeat until one echoes.
  const bool echoed = ask_until(
      *robot, [&] { robot->command_velocity({0.001, 0.0}); },
      [&] { return robot->odometry().value_or(bearnav::Odometry{}).pose.x == 0.001; }, 0.05);
  const double discovery_ms = since(created) * 1e3;
  if (!echoed) {
    reap();
    FAIL() << "no odometry echo from the peer process within " << kWaitSeconds << " s";
  }

  std::vector<double> round_trip_ms;
  for (int i = 1; i <= 100; ++i) {
    const double v = 0.01 * i;
    const auto sent = Clock::now();
    robot->command_velocity({v, 0.0});
    const bool back = advance_until(*robot, [&] { return robot->odometry().value_or(bearnav::Odometry{}).pose.x == v; });
    if (!back) break;
    round_trip_ms.push_back(since(sent) * 1e3);
    std::this_thread::sleep_until(sent + std::chrono::milliseconds(10));
  }
  EXPECT_EQ(round_trip_ms.size(), 100u) << "a command or its echo was lost";
  EXPECT_NEAR(robot->odometry().value_or(bearnav::Odometry{}).distance, 1.0 - 0.001, 1e-9);

  // Frames travel BEST_EFFORT as from a camera driver, so a lost one is asked for again.
  const auto frame_asked = Clock::now();
  const bool framed = ask_until(
      *robot, [&] { robot->command_velocity({0.0, 2.0}); },
      [&] {
        const cv::Mat image = robot->camera_frame().image;
        return !image.empty() && image.at<uint8_t>(479, 639) == 77;
      },
      0.3);
  EXPECT_TRUE(framed) << "no 640x480 frame from the peer process";
  const double frame_ms = since(frame_asked) * 1e3;
  robot->command_velocity({0.0, -1.0});
  EXPECT_EQ(reap(), 0) << "the peer process failed or did not stop";
  if (!round_trip_ms.empty())
    std::printf("[ros2] other process over lo: discovery -> first echo %.1f ms; cmd_vel -> odom "
                "round trip at 100 Hz p50 %.3f ms, p99 %.3f ms; 640x480 frame ask -> image %.2f ms\n",
                discovery_ms, percentile(round_trip_ms, 0.5), percentile(round_trip_ms, 0.99),
                frame_ms);
}

}  // namespace

namespace {

// The safe loop's part in the ros2 backend: it stops the robot when destroyed, says which
// topics have no publisher, and names the topic and policy of an incompatible QoS.

TEST_F(Ros2Robot, DestroyingTheBackendStopsTheRobot) {
  RobotPeer peer(91);
  const dds_entity_t cmd_vel = peer.reader(geometry_msgs_msg_dds__Twist__desc, "rt/cmd_vel");
  auto robot = make_robot({{"domain_id", 91}});
  ASSERT_TRUE(wait_for([&] { return matched_writer(cmd_vel); }));
  robot->command_velocity({0.4, 0.2});
  geometry_msgs_msg_dds__Twist_ twist{};
  ASSERT_TRUE(wait_for([&] { return take_twist(cmd_vel, &twist); }));
  ASSERT_EQ(twist.linear.x, 0.4);
  robot.reset();  // as when an exception unwinds past the engine
  ASSERT_TRUE(wait_for([&] { return take_twist(cmd_vel, &twist); }));
  EXPECT_EQ(twist.linear.x, 0.0);
  EXPECT_EQ(twist.angular.z, 0.0);
}

TEST_F(Ros2Robot, InputsSayWhetherAPublisherIsThere) {
  RobotPeer peer(92);
  const auto robot = make_robot({{"domain_id", 92}});
  EXPECT_EQ(robot->describe_input("odometry"),
            "odometry on /odom (nav_msgs/Odometry, reliable, no publisher)");
  EXPECT_EQ(robot->describe_input("camera"),
            "camera on /camera/image_raw (sensor_msgs/Image, best effort, no publisher)");
  const dds_entity_t odom = peer.writer(nav_msgs_msg_dds__Odometry__desc, "rt/odom", true);
  ASSERT_TRUE(wait_for([&] { return matched_reader(odom); }));
  EXPECT_EQ(robot->describe_input("odometry"),
            "odometry on /odom (nav_msgs/Odometry, reliable, 1 publisher(s))");
  EXPECT_TRUE(robot->velocity_limits().has_value());
}

TEST_F(Ros2Robot, AnIncompatibleQosIsAnErrorNamingTheTopicAndPolicy) {
  RobotPeer peer(93);
  const auto robot = make_robot({{"domain_id", 93}, {"image_qos", "reliable"}});
  // A camera driver publishing BEST_EFFORT cannot serve a RELIABLE subscription.
  peer.writer(sensor_msgs_msg_dds__Image__desc, "rt/camera/image_raw", false);
  std::string error;
  wait_for([&] {
    try {
      robot->advance(0.01);
      return false;
    } catch (const bearnav::Error& e) {
      error = e.what();
      return true;
    }
  });
  EXPECT_NE(error.find("/camera/image_raw"), std::string::npos) << error;
  EXPECT_NE(error.find("policy: reliability"), std::string::npos) << error;
}

}  // namespace

namespace {

// Takes one sample of type Sample from `reader` into a copy made by `copy`, if one is waiting.
template <class Sample, class Copy>
bool take_one(dds_entity_t reader, Copy&& copy) {
  void* samples[1] = {};
  dds_sample_info_t info;
  const int taken = dds_take(reader, samples, &info, 1, 1);
  if (taken <= 0) return false;
  if (info.valid_data) copy(*static_cast<const Sample*>(samples[0]));
  dds_return_loan(reader, samples, taken);
  return info.valid_data;
}

TEST_F(Ros2Robot, DebugTopicsCarryTheVoteAndTheMatchPictureOfRepeatSteps) {
  RobotPeer peer(90);
  const dds_entity_t votes =
      peer.reader(std_msgs_msg_dds__Float32MultiArray__desc, "rt/robot1/bearnav/vote");
  const dds_entity_t pictures =
      peer.reader(sensor_msgs_msg_dds__Image__desc, "rt/robot1/bearnav/match_image");
  EXPECT_EQ(make_robot({{"domain_id", 90}})->observer(), nullptr) << "debug output is off by default";
  const auto robot = make_robot({{"domain_id", 90},
                                 {"namespace", "/robot1"},
                                 {"camera", {{"width", 64}, {"height", 48}, {"hfov_deg", 60}}},
                                 {"debug", {{"enabled", true}}}});
  bearnav::StepObserver* observer = robot->observer();
  ASSERT_NE(observer, nullptr);
  ASSERT_TRUE(wait_for([&] { return matched_writer(votes) && matched_writer(pictures); }));

  bearnav::TelemetryRecord record;
  record.shift_px = 12.5;
  record.votes = 17;
  record.conclusive = true;
  record.bearing_rad = -0.0625;
  record.correction = 0.125;
  record.distance = 3.25;
  record.map_index = 4;
  bearnav::AlignResult aligned;
  aligned.vote.conclusive = true;
  aligned.vote.shift_px = 12.5;
  aligned.vote.support = 17;
  aligned.vote.scores = {0, 1, 5, 17, 4, 0};
  aligned.vote.curve_origin_px = 0;
  aligned.vote.curve_step_px = 4;
  bearnav::StepSnapshot snapshot;
  snapshot.record = &record;
  snapshot.image = cv::Mat(48, 64, CV_8UC1, cv::Scalar(90));
  snapshot.aligned = &aligned;

  // A teach publishes nothing.
  snapshot.teaching = true;
  observer->on_step(snapshot);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_FALSE(take_one<std_msgs_msg_dds__Float32MultiArray_>(votes, [](const auto&) {}));

  snapshot.teaching = false;
  observer->on_step(snapshot);
  std::vector<float> vote;
  ASSERT_TRUE(wait_for([&] {
    return take_one<std_msgs_msg_dds__Float32MultiArray_>(votes, [&](const auto& message) {
      vote.assign(message.data._buffer, message.data._buffer + message.data._length);
    });
  }));
  EXPECT_EQ(vote, (std::vector<float>{12.5f, 17.f, 1.f, -0.0625f, 0.125f, 3.25f, 4.f}));
  uint32_t width = 0, height = 0, step = 0, bytes = 0;
  std::string encoding;
  ASSERT_TRUE(wait_for([&] {
    return take_one<sensor_msgs_msg_dds__Image_>(pictures, [&](const auto& image) {
      width = image.width;
      height = image.height;
      step = image.step;
      bytes = image.data._length;
      encoding = image.encoding;
    });
  }));
  EXPECT_EQ(encoding, "bgr8");
  EXPECT_EQ(width, 320u) << "a 64 pixel view is padded to room for the vote's chart";
  EXPECT_GT(height, 2u * 48) << "the map above the view, the vote's curve below";
  EXPECT_EQ(step, width * 3);
  EXPECT_EQ(bytes, step * height);
}

}  // namespace
