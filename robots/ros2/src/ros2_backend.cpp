#include "ros2_backend.hpp"

#include <chrono>
#include <cmath>

#include "bearnav/error.hpp"
#include "bearnav/params.hpp"
#include "bearnav/ros_debug.hpp"
#include "geometry_msgs.h"
#include "nav_msgs.h"
#include "sensor_msgs.h"
#include "std_msgs.h"

namespace bearnav::ros2 {

const char* default_params() {
  static const std::string params = ros_robot_default_params(R"json(
  // DDS domain = ROS_DOMAIN_ID of the robot's nodes.
  "domain_id": 0,
  // "sensor_data" (BEST_EFFORT, depth 5: matches any camera publisher) or "reliable" (RELIABLE,
  // depth 10: only matches reliable publishers).
  "image_qos": "sensor_data",)json");
  return params.c_str();
}

namespace {

// The DDS topic rmw_cyclonedds uses for a resolved ROS topic: "rt" + the name.
std::string dds_topic(const std::string& ros_topic) { return "rt" + ros_topic; }

// Names of the QoS policies Cyclone reports as incompatible, as ROS users know them.
std::string policy_name(dds_qos_policy_id_t policy) {
  switch (policy) {
    case DDS_RELIABILITY_QOS_POLICY_ID: return "reliability";
    case DDS_DURABILITY_QOS_POLICY_ID: return "durability";
    case DDS_DEADLINE_QOS_POLICY_ID: return "deadline";
    case DDS_LIVELINESS_QOS_POLICY_ID: return "liveliness";
    case DDS_HISTORY_QOS_POLICY_ID: return "history";
    case DDS_DATA_REPRESENTATION_QOS_POLICY_ID: return "data representation";
    case DDS_OWNERSHIP_QOS_POLICY_ID: return "ownership";
    default: return "policy " + std::to_string(static_cast<int>(policy));
  }
}

bool has_subscriber(dds_entity_t writer) {
  dds_publication_matched_status_t matched{};
  return dds_get_publication_matched_status(writer, &matched) == DDS_RETCODE_OK &&
         matched.current_count > 0;
}

}  // namespace

// Writes with zero blocking time (RosQos::Debug): a viewer that cannot keep up loses pictures
// instead of stalling the control loop.
class Ros2Backend::DebugPublisher : public RosDebugObserver {
 public:
  DebugPublisher(DdsParticipant& participant, const RosRobotSettings& settings)
      : picture_(participant.create_writer(sensor_msgs_msg_dds__Image__desc,
                                           dds_topic(settings.debug.image), RosQos::Debug)),
        vote_(participant.create_writer(std_msgs_msg_dds__Float32MultiArray__desc,
                                        dds_topic(settings.debug.vote), RosQos::Debug)) {}

 private:
  bool vote_wanted() const override { return has_subscriber(vote_); }
  void publish_vote(const std::vector<float>& values) override {
    std_msgs_msg_dds__Float32MultiArray_ vote{};
    vote.data._buffer = const_cast<float*>(values.data());
    vote.data._length = vote.data._maximum = static_cast<uint32_t>(values.size());
    dds_write(vote_, &vote);
  }
  bool picture_wanted() const override { return has_subscriber(picture_); }
  void publish_picture(const cv::Mat& picture) override {
    const auto stamp = std::chrono::system_clock::now().time_since_epoch();
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(stamp).count();
    sensor_msgs_msg_dds__Image_ message{};
    message.header.stamp.sec = static_cast<int32_t>(ns / 1000000000);
    message.header.stamp.nanosec = static_cast<uint32_t>(ns % 1000000000);
    message.header.frame_id = const_cast<char*>("");
    message.width = static_cast<uint32_t>(picture.cols);
    message.height = static_cast<uint32_t>(picture.rows);
    message.encoding = const_cast<char*>("bgr8");
    message.step = static_cast<uint32_t>(picture.cols * 3);
    message.data._buffer = picture.data;
    message.data._length = message.data._maximum = message.step * message.height;
    dds_write(picture_, &message);
  }

  dds_entity_t picture_, vote_;
};

Ros2Backend::DdsSettings Ros2Backend::read_dds_settings(const nlohmann::json& values) {
  const Params params(values);
  DdsSettings settings;
  // Cyclone's port mapping leaves room for domains 0..232 only.
  settings.domain_id = params.integer_in("domain_id", 0, 232);
  settings.reliable_images = params.one_of("image_qos", {"sensor_data", "reliable"}) == "reliable";
  return settings;
}

Ros2Backend::Ros2Backend(const nlohmann::json& values)
    : RosRobotBackend(read_ros_robot_settings(values, RosVersion::Two)),
      dds_settings_(read_dds_settings(values)),
      participant_(dds_settings_.domain_id) {
  const auto& topics = settings().topics;
  image_reader_ = participant_.create_reader(
      sensor_msgs_msg_dds__Image__desc, dds_topic(topics.image),
      dds_settings_.reliable_images ? RosQos::Default : RosQos::SensorData);
  odometry_reader_ = participant_.create_reader(nav_msgs_msg_dds__Odometry__desc,
                                                dds_topic(topics.odometry), RosQos::Default);
  cmd_vel_writer_ = participant_.create_writer(geometry_msgs_msg_dds__Twist__desc,
                                               dds_topic(topics.cmd_vel), RosQos::Default);
  if (!topics.operator_cmd_vel.empty())
    operator_reader_ = participant_.create_reader(
        geometry_msgs_msg_dds__Twist__desc, dds_topic(topics.operator_cmd_vel), RosQos::Default);
  if (!topics.teach_stop.empty())
    teach_stop_reader_ = participant_.create_reader(
        std_msgs_msg_dds__Bool__desc, dds_topic(topics.teach_stop), RosQos::Default);
  if (settings().debug.enabled) debug_ = std::make_unique<DebugPublisher>(participant_, settings());
}

Ros2Backend::~Ros2Backend() {
  geometry_msgs_msg_dds__Twist_ zero{};
  dds_write(cmd_vel_writer_, &zero);
}

StepObserver* Ros2Backend::observer() { return debug_.get(); }

std::string Ros2Backend::describe_input(const std::string& input) const {
  const auto of = [&](dds_entity_t reader, const std::string& topic, const std::string& type,
                      const char* qos) {
    dds_subscription_matched_status_t matched{};
    dds_get_subscription_matched_status(reader, &matched);
    return describe(input, topic, type + ", " + qos, int(matched.current_count));
  };
  const auto& topics = settings().topics;
  if (input == "odometry")
    return of(odometry_reader_, topics.odometry, "nav_msgs/Odometry", "reliable");
  if (input == "camera")
    return of(image_reader_, topics.image, "sensor_msgs/Image",
              dds_settings_.reliable_images ? "reliable" : "best effort");
  if (input == "operator" && operator_reader_)
    return of(operator_reader_, topics.operator_cmd_vel, "geometry_msgs/Twist", "reliable");
  return input;
}

void Ros2Backend::check_qos(dds_entity_t endpoint, const std::string& topic, bool reader) const {
  dds_qos_policy_id_t policy{};
  std::uint32_t total = 0;
  if (reader) {
    dds_requested_incompatible_qos_status_t status{};
    if (dds_get_requested_incompatible_qos_status(endpoint, &status) < 0) return;
    total = status.total_count;
    policy = static_cast<dds_qos_policy_id_t>(status.last_policy_id);
  } else {
    dds_offered_incompatible_qos_status_t status{};
    if (dds_get_offered_incompatible_qos_status(endpoint, &status) < 0) return;
    total = status.total_count;
    policy = static_cast<dds_qos_policy_id_t>(status.last_policy_id);
  }
  if (total > 0)
    throw Error("ros2 robot: " + topic + ": a peer's QoS is incompatible with bearnav's " +
                (reader ? "subscription" : "publisher") + " (policy: " + policy_name(policy) +
                "); match the robot's QoS, e.g. /image_qos \"sensor_data\" for a best-effort camera");
}

void Ros2Backend::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt))
    throw Error("ros2 robot: advance() needs a time step > 0 s, got " + std::to_string(dt));
  const auto& topics = settings().topics;
  check_qos(image_reader_, topics.image, true);
  check_qos(odometry_reader_, topics.odometry, true);
  check_qos(cmd_vel_writer_, topics.cmd_vel, false);
  if (operator_reader_) check_qos(operator_reader_, topics.operator_cmd_vel, true);
  // Only the newest frame is kept, but each one is decoded so a bad frame is reported at once.
  take_each<sensor_msgs_msg_dds__Image_>(
      image_reader_, topics.image, [&](const sensor_msgs_msg_dds__Image_& image) {
        received_image(image.encoding ? image.encoding : "", static_cast<int>(image.width),
                       static_cast<int>(image.height), image.step, image.data._buffer,
                       image.data._length, "ros2 robot: image on " + topics.image + ": ");
      });
  take_each<nav_msgs_msg_dds__Odometry_>(
      odometry_reader_, topics.odometry, [&](const nav_msgs_msg_dds__Odometry_& message) {
        const auto& pose = message.pose.pose;
        const auto& q = pose.orientation;
        received_odometry(pose.position.x, pose.position.y, q.x, q.y, q.z, q.w);
      });
  if (operator_reader_)
    take_each<geometry_msgs_msg_dds__Twist_>(
        operator_reader_, topics.operator_cmd_vel, [&](const geometry_msgs_msg_dds__Twist_& twist) {
          received_operator(twist.linear.x, twist.angular.z);
        });
  if (teach_stop_reader_)
    take_each<std_msgs_msg_dds__Bool_>(
        teach_stop_reader_, topics.teach_stop,
        [&](const std_msgs_msg_dds__Bool_& stop) { received_teach_stop(stop.data); });
}

void Ros2Backend::command_velocity(const Velocity& velocity) {
  const std::string& topic = settings().topics.cmd_vel;
  if (!std::isfinite(velocity.linear) || !std::isfinite(velocity.angular))
    throw Error("ros2 robot: refusing to send a non-finite velocity command to " + topic);
  geometry_msgs_msg_dds__Twist_ twist{};
  twist.linear.x = velocity.linear;
  twist.angular.z = velocity.angular;
  const dds_return_t written = dds_write(cmd_vel_writer_, &twist);
  if (written < 0)
    throw Error("ros2 robot: writing " + topic + " failed: " + dds_strretcode(written));
}

}  // namespace bearnav::ros2
