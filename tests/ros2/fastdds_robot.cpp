// A ROS 2 robot built on eProsima Fast DDS (ROS 2's default middleware) for the ros2 backend's
// interop test: the test PanoramaRobot behind rt/cmd_vel, rt/odom at 50 Hz, a camera on
// rt/camera/image_raw at 10 Hz and, while teaching, the operator's rt/joy_cmd_vel and
// rt/teach_stop, with the QoS rclcpp gives them. Counts bearnav's debug topics and writes what it
// saw to a result file as it goes. Loopback only: Fast DDS's builtin transports (UDP on every
// interface, shared memory) are off and one UDPv4 transport is restricted to 127.0.0.1.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <thread>

#include "fastdds_messages.hpp"
#include "test_robot.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace msg = bearnav::test::ros2msg;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};

// One participant and its endpoints, with the rclcpp QoS profiles.
class Node {
 public:
  explicit Node(int domain) {
    fdds::DomainParticipantQos qos;
    qos.name("bearnav_fastdds_test_robot");
    qos.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
    qos.transport().user_transports.push_back(udp);
    // Cyclone pinned to lo does unicast discovery only; reach its first participant ports
    // (7400 + 250 domain + 10 + 2 index, the RTPS well-known ports) directly.
    for (int index = 0; index < 10; ++index) {
      eprosima::fastrtps::rtps::Locator_t peer;
      eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
      peer.port = static_cast<std::uint32_t>(7400 + 250 * domain + 10 + 2 * index);
      qos.wire_protocol().builtin.initialPeersList.push_back(peer);
    }
    participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(domain, qos);
    if (!participant_) throw std::runtime_error("no Fast DDS participant");
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  }
  ~Node() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  // rclcpp's default (RELIABLE, KEEP_LAST 10, VOLATILE) or SensorDataQoS (BEST_EFFORT, 5).
  template <class Message>
  fdds::DataWriter* writer(const std::string& topic, bool reliable) {
    fdds::DataWriterQos qos = publisher_->get_default_datawriter_qos();
    qos.reliability().kind = reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = reliable ? 10 : 5;
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;  // Fast DDS's default is TRANSIENT_LOCAL
    return publisher_->create_datawriter(topic_of<Message>(topic), qos);
  }
  template <class Message>
  fdds::DataReader* reader(const std::string& topic) {
    fdds::DataReaderQos qos = subscriber_->get_default_datareader_qos();
    qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;  // Fast DDS's default: BEST_EFFORT
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 10;
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    return subscriber_->create_datareader(topic_of<Message>(topic), qos);
  }

 private:
  template <class Message>
  fdds::Topic* topic_of(const std::string& name) {
    fdds::TypeSupport type(new msg::CdrType<Message>());
    type.register_type(participant_);
    fdds::Topic* topic = participant_->create_topic(name, Message::kType, fdds::TOPIC_QOS_DEFAULT);
    if (!topic) throw std::runtime_error("no Fast DDS topic " + name);
    return topic;
  }
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
};

template <class Message, class Use>
void take_all(fdds::DataReader* reader, Use&& use) {
  Message message;
  fdds::SampleInfo info;
  while (reader->take_next_sample(&message, &info) == ReturnCode_t::RETCODE_OK)
    if (info.valid_data) use(message);
}

msg::Header header_at(double seconds, const char* frame) {
  msg::Header header;
  header.stamp.sec = static_cast<std::int32_t>(std::floor(seconds));
  header.stamp.nanosec = static_cast<std::uint32_t>((seconds - std::floor(seconds)) * 1e9);
  header.frame_id = frame;
  return header;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: %s teach|repeat DOMAIN HEADING TEACH_SECONDS RESULT\n", argv[0]);
    return 2;
  }
  const std::string mode = argv[1];
  const int domain = std::stoi(argv[2]);
  bearnav::test::PanoramaRobot robot(std::stod(argv[3]), std::stod(argv[4]));
  const std::string result_file = argv[5];
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });

  Node node(domain);
  auto* odom = node.writer<msg::Odometry>("rt/odom", true);
  auto* camera = node.writer<msg::Image>("rt/camera/image_raw", false);
  auto* teleop = node.writer<msg::Twist>("rt/joy_cmd_vel", true);
  auto* teach_stop = node.writer<msg::Bool>("rt/teach_stop", true);
  auto* cmd_vel = node.reader<msg::Twist>("rt/cmd_vel");
  auto* vote = node.reader<msg::Float32MultiArray>("rt/bearnav/vote");
  auto* picture = node.reader<msg::Image>("rt/bearnav/match_image");
  if (!odom || !camera || !teleop || !teach_stop || !cmd_vel || !vote || !picture) {
    std::fprintf(stderr, "fastdds robot: an endpoint could not be created\n");
    return 3;
  }

  using bearnav::test::PanoramaRobot;
  const auto start = Clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  bearnav::test::TestRobotReport report;
  // How long bearnav's cmd_vel writer stayed matched after its last command: bearnav exits
  // right after that command, so this is how long Fast DDS takes to notice it has gone.
  double last_command = -1.0, writer_gone_after = -1.0;
  bool writer_matched = false;
  for (int step = 0; !g_stop; ++step) {
    const auto period = Clock::now();
    const double now = seconds();
    take_all<msg::Twist>(cmd_vel, [&](const msg::Twist& twist) {
      robot.command(twist.linear.x, twist.angular.z, now);
      last_command = now;
    });
    take_all<msg::Float32MultiArray>(vote, [&](const msg::Float32MultiArray& message) {
      ++report.votes;
      if (message.data.size() == 7 && message.data[2] == 1.f) ++report.conclusive_votes;
    });
    take_all<msg::Image>(picture, [&](const msg::Image& image) {
      if (image.width > 0 && image.data.size() == std::size_t(image.step) * image.height)
        ++report.pictures;
    });
    fdds::SubscriptionMatchedStatus matched;
    cmd_vel->get_subscription_matched_status(matched);
    if (matched.current_count > 0) writer_matched = true;
    if (writer_matched && matched.current_count == 0 && writer_gone_after < 0 && last_command >= 0)
      writer_gone_after = now - last_command;

    robot.advance_to(now);
    msg::Odometry o;
    o.header = header_at(now, "odom");
    o.child_frame_id = "base_link";
    o.position = {robot.x(), robot.y(), 0.0};
    o.orientation[2] = std::sin(robot.theta() / 2);
    o.orientation[3] = std::cos(robot.theta() / 2);
    odom->write(&o);
    if (step % 5 == 0) {
      msg::Image image;
      image.header = header_at(now, "camera");
      image.width = PanoramaRobot::kWidth;
      image.height = PanoramaRobot::kHeight;
      image.encoding = "mono8";
      image.step = PanoramaRobot::kWidth;
      image.data = robot.view();
      camera->write(&image);
    }
    if (mode == "teach") {
      msg::Twist operator_twist;
      operator_twist.linear.x = robot.operator_speed(now);
      teleop->write(&operator_twist);
      if (robot.teach_over(now)) {
        msg::Bool stop;
        stop.data = true;
        teach_stop->write(&stop);
      }
    }
    if (step % 10 == 0) {
      const auto seen = bearnav::test::report_of(robot);
      report.commands = seen.commands;
      report.linear = seen.linear;
      report.angular = seen.angular;
      report.theta = seen.theta;
      report.x = seen.x;
      report.write(result_file);
    }
    std::this_thread::sleep_until(period + std::chrono::milliseconds(20));
  }
  std::ofstream(result_file + ".writer_gone") << writer_gone_after << "\n";
  return 0;
}
