#include "ros1_backend.hpp"

#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <ros/names.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float32MultiArray.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "bearnav/error.hpp"
#include "bearnav/map.hpp"
#include "bearnav/params.hpp"
#include "bearnav/viz.hpp"

namespace bearnav::ros1 {

const char* const kDefaultParams = R"json({
  // Put in front of every topic below, e.g. "/robot1"; "" for none.
  "namespace": "",
  // Absolute ROS topic names. operator_cmd_vel and teach_stop may be "" to switch them off.
  "topics": {
    "image": "/camera/image_raw",         // sensor_msgs/Image, mono8, rgb8 or bgr8
    "odometry": "/odom",                  // nav_msgs/Odometry
    "cmd_vel": "/cmd_vel",                // geometry_msgs/Twist, published by bearnav
    "operator_cmd_vel": "/joy_cmd_vel",   // geometry_msgs/Twist from the operator's teleop
    "teach_stop": "/teach_stop"           // std_msgs/Bool; true ends the teach
  },
  // The camera's frame size (every frame must have it) and horizontal field of view.
  "camera": {"width": 640, "height": 480, "hfov_deg": 60.0},
  // Seconds without an operator twist after which the operator's command is zero.
  "operator_timeout": 0.5,
  // Metres the odometry position must move before it counts as travelled distance.
  "distance_deadband": 0.01,
  // While repeating, publish the match picture (sensor_msgs/Image, bgr8: the local map above the
  // view, inliers green, the vote's curve) and the vote (std_msgs/Float32MultiArray: shift_px,
  // support, conclusive 0/1, bearing_rad, correction rad/s, distance m, map_index), each only
  // while someone subscribes.
  "debug": {"enabled": false, "image": "/bearnav/match_image", "vote": "/bearnav/vote"},
  // What bearnav may command (m/s, rad/s, m/s^2, rad/s^2): conservative until set for the robot.
  "limits": {"max_linear": 0.5, "max_angular": 1.0, "max_linear_accel": 0.5,
             "max_angular_accel": 1.0}
})json";

namespace {

// roscpp keeps global state that ros::shutdown cannot reset.
std::atomic<bool> g_initialised{false};

// `section` ("/topics") names where the key sits, for the error.
std::string ros_topic(const Params& topics, const std::string& section,
                      const std::string& ros_namespace, const std::string& key, bool may_be_off) {
  const std::string name = topics.string(key);
  if (name.empty() && may_be_off) return "";
  std::string problem;
  if (name.empty() || name[0] != '/' || !ros::names::validate(name, problem))
    throw ParamError(section + "/" + key, "expected an absolute ROS name such as \"/odom\", got \"" +
                                           name + "\"" + (problem.empty() ? "" : ": " + problem));
  return ros_namespace + name;
}

}  // namespace

struct Ros1Backend::Node {
  ros::NodeHandle handle;
  ros::Subscriber image, odometry, operator_cmd_vel, teach_stop;
  ros::Publisher cmd_vel;
};

class Ros1Backend::DebugPublisher : public StepObserver {
 public:
  DebugPublisher(ros::NodeHandle& handle, const Settings& settings)
      : image_(handle.advertise<sensor_msgs::Image>(settings.debug_image, 1)),
        vote_(handle.advertise<std_msgs::Float32MultiArray>(settings.debug_vote, 10)) {}

  void on_step(const StepSnapshot& snapshot) override {
    if (snapshot.teaching || !snapshot.record) return;
    const TelemetryRecord& r = *snapshot.record;
    if (vote_.getNumSubscribers() > 0) {
      std_msgs::Float32MultiArray vote;
      vote.data = {float(r.shift_px), float(r.votes), r.conclusive ? 1.f : 0.f,
                   float(r.bearing_rad), float(r.correction), float(r.distance),
                   float(r.map_index)};
      vote_.publish(vote);
    }
    if (!snapshot.aligned || snapshot.image.empty() || image_.getNumSubscribers() == 0) return;
    // The map keeps a thumbnail: scaled to the view so the matches' coordinates fit both.
    cv::Mat map_image(snapshot.image.size(), CV_8UC1, cv::Scalar(0));
    if (snapshot.local_map && !snapshot.local_map->thumbnail.empty())
      cv::resize(snapshot.local_map->thumbnail, map_image, snapshot.image.size());
    const cv::Mat picture = draw_alignment(map_image, snapshot.image, *snapshot.aligned);
    sensor_msgs::Image message;
    message.header.stamp = ros::Time::now();
    message.width = picture.cols;
    message.height = picture.rows;
    message.encoding = picture.channels() == 1 ? "mono8" : "bgr8";
    message.step = picture.cols * picture.channels();
    message.data.resize(std::size_t(message.step) * picture.rows);
    for (int row = 0; row < picture.rows; ++row)
      std::memcpy(&message.data[std::size_t(row) * message.step], picture.ptr(row), message.step);
    image_.publish(message);
  }

 private:
  ros::Publisher image_, vote_;
};

Ros1Backend::Settings Ros1Backend::read_settings(const nlohmann::json& values) {
  const Params params(values);
  Settings settings;
  const Params camera(params.raw("camera"), "/camera");
  settings.camera = {camera.integer_in("width", 1, 16384), camera.integer_in("height", 1, 16384),
                     camera.number_in("hfov_deg", 1.0, 360.0) * M_PI / 180.0};
  const std::string ros_namespace = params.string("namespace");
  std::string problem;
  if (!ros_namespace.empty() &&
      (ros_namespace[0] != '/' || !ros::names::validate(ros_namespace, problem)))
    throw ParamError("/namespace", "expected \"\" or an absolute ROS name such as \"/robot1\"");
  const Params topics(params.raw("topics"), "/topics");
  settings.topics = {ros_topic(topics, "/topics", ros_namespace, "image", false),
                     ros_topic(topics, "/topics", ros_namespace, "odometry", false),
                     ros_topic(topics, "/topics", ros_namespace, "cmd_vel", false),
                     ros_topic(topics, "/topics", ros_namespace, "operator_cmd_vel", true),
                     ros_topic(topics, "/topics", ros_namespace, "teach_stop", true)};
  if (settings.topics.operator_cmd_vel == settings.topics.cmd_vel)
    throw ParamError("/topics/operator_cmd_vel",
                     "must differ from topics/cmd_vel, or bearnav reads its own commands back "
                     "as the operator's");
  const Params debug(params.raw("debug"), "/debug");
  settings.debug = debug.boolean("enabled");
  settings.debug_image = ros_topic(debug, "/debug", ros_namespace, "image", false);
  settings.debug_vote = ros_topic(debug, "/debug", ros_namespace, "vote", false);
  settings.operator_timeout = params.positive_number("operator_timeout");
  settings.distance_deadband = params.number_in("distance_deadband", 0.0, 1.0);
  const Params limits(params.raw("limits"), "/limits");
  settings.limits = {limits.positive_number("max_linear"), limits.positive_number("max_angular"),
                     limits.positive_number("max_linear_accel"),
                     limits.positive_number("max_angular_accel")};
  return settings;
}

Ros1Backend::Ros1Backend(const nlohmann::json& values)
    : settings_(read_settings(values)), odometry_(settings_.distance_deadband) {
  if (g_initialised.exchange(true))
    throw Error("ros1 robot: one ros1 backend per process (roscpp cannot initialise again "
                "after shutdown); run another bearnav process");
  int argc = 0;
  ros::init(argc, nullptr, "bearnav",
            ros::init_options::NoSigintHandler | ros::init_options::AnonymousName |
                ros::init_options::NoRosout);
  if (!ros::master::check())
    throw Error("ros1 robot: no ROS master at " + ros::master::getURI() +
                " (start roscore, or set ROS_MASTER_URI and ROS_IP)");
  ros::start();
  node_ = std::make_unique<Node>();
  const auto& topics = settings_.topics;
  node_->cmd_vel = node_->handle.advertise<geometry_msgs::Twist>(topics.cmd_vel, 10);
  node_->image = node_->handle.subscribe<sensor_msgs::Image>(
      topics.image, 2, [this](const sensor_msgs::ImageConstPtr& image) {
        image_ = decode_ros_image(image->encoding, int(image->width), int(image->height),
                                  image->step, image->data.data(), image->data.size(),
                                  settings_.camera,
                                  "ros1 robot: image on " + settings_.topics.image + ": ");
        image_stamp_ = now();
      });
  node_->odometry = node_->handle.subscribe<nav_msgs::Odometry>(
      topics.odometry, 10, [this](const nav_msgs::OdometryConstPtr& message) {
        const auto& pose = message->pose.pose;
        const auto& q = pose.orientation;
        odometry_.update({pose.position.x, pose.position.y,
                          yaw_from_quaternion(q.x, q.y, q.z, q.w)},
                         now());
        odometry_heard_ = true;
        odometry_stamp_ = now();
      });
  if (!topics.operator_cmd_vel.empty())
    node_->operator_cmd_vel = node_->handle.subscribe<geometry_msgs::Twist>(
        topics.operator_cmd_vel, 10, [this](const geometry_msgs::TwistConstPtr& twist) {
          operator_velocity_ = {twist->linear.x, twist->angular.z};
          operator_heard_ = Clock::now();
        });
  if (settings_.debug) debug_ = std::make_unique<DebugPublisher>(node_->handle, settings_);
  if (!topics.teach_stop.empty())
    node_->teach_stop = node_->handle.subscribe<std_msgs::Bool>(
        topics.teach_stop, 10, [this](const std_msgs::BoolConstPtr& stop) {
          if (stop->data) teach_stop_requested_ = true;
        });
}

Ros1Backend::~Ros1Backend() {
  if (!node_) return;
  node_->cmd_vel.publish(geometry_msgs::Twist());
  // roscpp sends from its own threads: give the zero twist time to leave before shutdown.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  debug_.reset();
  node_.reset();
  ros::shutdown();
}

StepObserver* Ros1Backend::observer() { return debug_.get(); }

double Ros1Backend::now() const {
  return std::chrono::duration<double>(Clock::now() - epoch_).count();
}

void Ros1Backend::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt))
    throw Error("ros1 robot: advance() needs a time step > 0 s, got " + std::to_string(dt));
  if (!ros::ok()) throw Error("ros1 robot: roscpp shut down (the master went away?)");
  ros::spinOnce();
}

std::optional<Odometry> Ros1Backend::odometry() {
  if (!odometry_heard_) return std::nullopt;
  Odometry odometry = odometry_.current();
  odometry.stamp = odometry_stamp_;
  return odometry;
}

void Ros1Backend::command_velocity(const Velocity& velocity) {
  if (!std::isfinite(velocity.linear) || !std::isfinite(velocity.angular))
    throw Error("ros1 robot: refusing to send a non-finite velocity command to " +
                settings_.topics.cmd_vel);
  geometry_msgs::Twist twist;
  twist.linear.x = velocity.linear;
  twist.angular.z = velocity.angular;
  node_->cmd_vel.publish(twist);
}

std::optional<OperatorCommand> Ros1Backend::operator_command() {
  if (settings_.topics.operator_cmd_vel.empty()) return std::nullopt;
  OperatorCommand command;
  const bool fresh =
      operator_heard_ &&
      std::chrono::duration<double>(Clock::now() - *operator_heard_).count() <=
          settings_.operator_timeout;
  if (fresh) command.velocity = operator_velocity_;
  command.finished = teach_stop_requested_;
  return command;
}

std::string Ros1Backend::describe_input(const std::string& input) const {
  const auto describe = [&](const ros::Subscriber& subscriber, const std::string& topic,
                            const char* type) {
    const std::uint32_t publishers = subscriber ? subscriber.getNumPublishers() : 0;
    return input + " on " + topic + " (" + type + ", " +
           (publishers > 0 ? std::to_string(publishers) + " publisher(s)"
                           : std::string("no publisher")) +
           ")";
  };
  if (input == "odometry") return describe(node_->odometry, settings_.topics.odometry, "nav_msgs/Odometry");
  if (input == "camera") return describe(node_->image, settings_.topics.image, "sensor_msgs/Image");
  if (input == "operator" && !settings_.topics.operator_cmd_vel.empty())
    return describe(node_->operator_cmd_vel, settings_.topics.operator_cmd_vel,
                    "geometry_msgs/Twist");
  return input;
}

}  // namespace bearnav::ros1
