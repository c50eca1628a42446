#include "ros2_backend.hpp"

#include <cmath>

#include "bearnav/error.hpp"
#include "bearnav/params.hpp"
#include "geometry_msgs.h"
#include "image_decoding.hpp"
#include "nav_msgs.h"
#include "ros_names.hpp"
#include "sensor_msgs.h"
#include "std_msgs.h"

namespace bearnav::ros2 {

const char* const kDefaultParams = R"json({
  // DDS domain = ROS_DOMAIN_ID of the robot's nodes.
  "domain_id": 0,
  // Put in front of every topic below, e.g. "/robot1"; "" for none.
  "namespace": "",
  // Absolute ROS 2 topic names. operator_cmd_vel and teach_stop may be "" to switch them off.
  "topics": {
    "image": "/camera/image_raw",         // sensor_msgs/Image, mono8, rgb8 or bgr8
    "odometry": "/odom",                  // nav_msgs/Odometry
    "cmd_vel": "/cmd_vel",                // geometry_msgs/Twist, written by bearnav
    "operator_cmd_vel": "/joy_cmd_vel",   // geometry_msgs/Twist from the operator's teleop
    "teach_stop": "/teach_stop"           // std_msgs/Bool; true ends the teach
  },
  // The camera's frame size (every frame must have it) and horizontal field of view.
  "camera": {"width": 640, "height": 480, "hfov_deg": 60.0},
  // "sensor_data" (BEST_EFFORT, depth 5: matches any camera publisher) or "reliable" (RELIABLE,
  // depth 10: only matches reliable publishers).
  "image_qos": "sensor_data",
  // Seconds without an operator twist after which the operator's command is zero.
  "operator_timeout": 0.5,
  // Metres the odometry position must move before it counts as travelled distance.
  "distance_deadband": 0.01,
  // What bearnav may command (m/s, rad/s, m/s^2, rad/s^2): conservative until set for the robot.
  "limits": {"max_linear": 0.5, "max_angular": 1.0, "max_linear_accel": 0.5,
             "max_angular_accel": 1.0}
})json";

namespace {

// DDS names of the configured topics, each checked as a ROS name.
std::string dds_topic(const Params& topics, const std::string& ros_namespace,
                      const std::string& key, bool may_be_off) {
  const std::string name = topics.string(key);
  check_absolute_ros_name(name, "/topics/" + key, may_be_off);
  return name.empty() ? "" : dds_topic_name(ros_namespace, name);
}

CameraInfo read_camera(const Params& params) {
  const Params camera(params.raw("camera"), "/camera");
  return {camera.integer_in("width", 1, 16384), camera.integer_in("height", 1, 16384),
          camera.number_in("hfov_deg", 1.0, 360.0) * M_PI / 180.0};
}

VelocityLimits read_limits(const Params& params) {
  const Params limits(params.raw("limits"), "/limits");
  return {limits.positive_number("max_linear"), limits.positive_number("max_angular"),
          limits.positive_number("max_linear_accel"), limits.positive_number("max_angular_accel")};
}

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

}  // namespace

Ros2Backend::Settings Ros2Backend::read_settings(const nlohmann::json& values) {
  const Params params(values);
  Settings settings;
  // Cyclone's port mapping leaves room for domains 0..232 only.
  settings.domain_id = params.integer_in("domain_id", 0, 232);
  settings.camera = read_camera(params);
  const std::string ros_namespace = params.string("namespace");
  if (!ros_namespace.empty()) check_absolute_ros_name(ros_namespace, "/namespace", false);
  const Params topics(params.raw("topics"), "/topics");
  settings.topics = {dds_topic(topics, ros_namespace, "image", false),
                     dds_topic(topics, ros_namespace, "odometry", false),
                     dds_topic(topics, ros_namespace, "cmd_vel", false),
                     dds_topic(topics, ros_namespace, "operator_cmd_vel", true),
                     dds_topic(topics, ros_namespace, "teach_stop", true)};
  if (settings.topics.operator_cmd_vel == settings.topics.cmd_vel)
    throw ParamError("/topics/operator_cmd_vel",
                     "must differ from topics/cmd_vel, or bearnav reads its own commands back "
                     "as the operator's");
  settings.reliable_images = params.one_of("image_qos", {"sensor_data", "reliable"}) == "reliable";
  settings.operator_timeout = params.positive_number("operator_timeout");
  settings.distance_deadband = params.number_in("distance_deadband", 0.0, 1.0);
  settings.limits = read_limits(params);
  return settings;
}

Ros2Backend::Ros2Backend(const nlohmann::json& values)
    : settings_(read_settings(values)),
      odometry_(settings_.distance_deadband),
      participant_(settings_.domain_id) {
  const auto& topics = settings_.topics;
  image_reader_ = participant_.create_reader(
      sensor_msgs_msg_dds__Image__desc, topics.image,
      settings_.reliable_images ? RosQos::Default : RosQos::SensorData);
  odometry_reader_ = participant_.create_reader(nav_msgs_msg_dds__Odometry__desc,
                                                topics.odometry, RosQos::Default);
  cmd_vel_writer_ = participant_.create_writer(geometry_msgs_msg_dds__Twist__desc,
                                               topics.cmd_vel, RosQos::Default);
  if (!topics.operator_cmd_vel.empty())
    operator_reader_ = participant_.create_reader(geometry_msgs_msg_dds__Twist__desc,
                                                  topics.operator_cmd_vel, RosQos::Default);
  if (!topics.teach_stop.empty())
    teach_stop_reader_ = participant_.create_reader(std_msgs_msg_dds__Bool__desc,
                                                    topics.teach_stop, RosQos::Default);
}

Ros2Backend::~Ros2Backend() {
  geometry_msgs_msg_dds__Twist_ zero{};
  dds_write(cmd_vel_writer_, &zero);
}

double Ros2Backend::now() const {
  return std::chrono::duration<double>(Clock::now() - epoch_).count();
}

std::optional<Odometry> Ros2Backend::odometry() {
  if (!odometry_heard_) return std::nullopt;
  Odometry odometry = odometry_.current();
  odometry.stamp = odometry_stamp_;
  return odometry;
}

std::string Ros2Backend::describe_input(const std::string& input) const {
  const auto describe = [&](dds_entity_t reader, const std::string& topic, const char* type,
                            const char* qos) {
    dds_subscription_matched_status_t matched{};
    dds_get_subscription_matched_status(reader, &matched);
    return input + " on " + ros_topic_name(topic) + " (" + type + ", " + qos + ", " +
           (matched.current_count > 0 ? std::to_string(matched.current_count) + " publisher(s)"
                                      : std::string("no publisher")) +
           ")";
  };
  if (input == "odometry")
    return describe(odometry_reader_, settings_.topics.odometry, "nav_msgs/Odometry", "reliable");
  if (input == "camera")
    return describe(image_reader_, settings_.topics.image, "sensor_msgs/Image",
                    settings_.reliable_images ? "reliable" : "best effort");
  if (input == "operator" && operator_reader_)
    return describe(operator_reader_, settings_.topics.operator_cmd_vel, "geometry_msgs/Twist",
                    "reliable");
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
    throw Error("ros2 robot: " + ros_topic_name(topic) + ": a peer's QoS is incompatible with bearnav's " +
                (reader ? "subscription" : "publisher") + " (policy: " + policy_name(policy) +
                "); match the robot's QoS, e.g. /image_qos \"sensor_data\" for a best-effort camera");
}

void Ros2Backend::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt))
    throw Error("ros2 robot: advance() needs a time step > 0 s, got " + std::to_string(dt));
  check_qos(image_reader_, settings_.topics.image, true);
  check_qos(odometry_reader_, settings_.topics.odometry, true);
  check_qos(cmd_vel_writer_, settings_.topics.cmd_vel, false);
  if (operator_reader_) check_qos(operator_reader_, settings_.topics.operator_cmd_vel, true);
  // Only the newest frame is kept, but each one is decoded so a bad frame is reported at once.
  take_each<sensor_msgs_msg_dds__Image_>(
      image_reader_, settings_.topics.image, [&](const sensor_msgs_msg_dds__Image_& image) {
        image_ = decode_image(image, settings_.camera, settings_.topics.image);
        image_stamp_ = now();
      });
  take_each<nav_msgs_msg_dds__Odometry_>(
      odometry_reader_, settings_.topics.odometry, [&](const nav_msgs_msg_dds__Odometry_& message) {
        const auto& pose = message.pose.pose;
        const auto& q = pose.orientation;
        odometry_.update({pose.position.x, pose.position.y, yaw_from_quaternion(q.x, q.y, q.z, q.w)},
                         now());
        odometry_heard_ = true;
        odometry_stamp_ = now();
      });
  if (operator_reader_)
    take_each<geometry_msgs_msg_dds__Twist_>(
        operator_reader_, settings_.topics.operator_cmd_vel, [&](const geometry_msgs_msg_dds__Twist_& twist) {
          operator_velocity_ = {twist.linear.x, twist.angular.z};
          operator_heard_ = Clock::now();
        });
  if (teach_stop_reader_)
    take_each<std_msgs_msg_dds__Bool_>(teach_stop_reader_, settings_.topics.teach_stop,
                                       [&](const std_msgs_msg_dds__Bool_& stop) {
                                         if (stop.data) teach_stop_requested_ = true;
                                       });
}

void Ros2Backend::command_velocity(const Velocity& velocity) {
  if (!std::isfinite(velocity.linear) || !std::isfinite(velocity.angular))
    throw Error("ros2 robot: refusing to send a non-finite velocity command to " +
                settings_.topics.cmd_vel);
  geometry_msgs_msg_dds__Twist_ twist{};
  twist.linear.x = velocity.linear;
  twist.angular.z = velocity.angular;
  const dds_return_t written = dds_write(cmd_vel_writer_, &twist);
  if (written < 0)
    throw Error("ros2 robot: writing " + settings_.topics.cmd_vel + " failed: " + dds_strretcode(written));
}

std::optional<OperatorCommand> Ros2Backend::operator_command() {
  if (!operator_reader_) return std::nullopt;
  OperatorCommand command;
  const bool fresh = operator_heard_ && std::chrono::duration<double>(Clock::now() -
                                                                      *operator_heard_)
                                                .count() <= settings_.operator_timeout;
  if (fresh) command.velocity = operator_velocity_;
  command.finished = teach_stop_requested_;
  return command;
}

}  // namespace bearnav::ros2
