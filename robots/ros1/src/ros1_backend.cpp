#include "ros1_backend.hpp"

#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float32MultiArray.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "bearnav/error.hpp"
#include "bearnav/ros_debug.hpp"

namespace bearnav::ros1 {

const char* default_params() {
  static const std::string params = ros_robot_default_params("");
  return params.c_str();
}

namespace {

// roscpp keeps global state that ros::shutdown cannot reset.
std::atomic<bool> g_initialised{false};

}  // namespace

struct Ros1Backend::Node {
  ros::NodeHandle handle;
  ros::Subscriber image, odometry, operator_cmd_vel, teach_stop;
  ros::Publisher cmd_vel;
};

class Ros1Backend::DebugPublisher : public RosDebugObserver {
 public:
  DebugPublisher(ros::NodeHandle& handle, const RosRobotSettings& settings)
      : image_(handle.advertise<sensor_msgs::Image>(settings.debug.image, 1)),
        vote_(handle.advertise<std_msgs::Float32MultiArray>(settings.debug.vote, 10)) {}

 private:
  bool vote_wanted() const override { return vote_.getNumSubscribers() > 0; }
  void publish_vote(const std::vector<float>& values) override {
    std_msgs::Float32MultiArray vote;
    vote.data = values;
    vote_.publish(vote);
  }
  bool picture_wanted() const override { return image_.getNumSubscribers() > 0; }
  void publish_picture(const cv::Mat& picture) override {
    sensor_msgs::Image message;
    message.header.stamp = ros::Time::now();
    message.width = picture.cols;
    message.height = picture.rows;
    message.encoding = "bgr8";
    message.step = picture.cols * 3;
    message.data.assign(picture.data, picture.data + std::size_t(message.step) * picture.rows);
    image_.publish(message);
  }

  ros::Publisher image_, vote_;
};

Ros1Backend::Ros1Backend(const nlohmann::json& values)
    : RosRobotBackend(read_ros_robot_settings(values, RosVersion::One)) {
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
  const auto& topics = settings().topics;
  node_->cmd_vel = node_->handle.advertise<geometry_msgs::Twist>(topics.cmd_vel, 10);
  node_->image = node_->handle.subscribe<sensor_msgs::Image>(
      topics.image, 2, [this](const sensor_msgs::ImageConstPtr& image) {
        received_image(image->encoding, int(image->width), int(image->height), image->step,
                       image->data.data(), image->data.size(),
                       "ros1 robot: image on " + settings().topics.image + ": ");
      });
  node_->odometry = node_->handle.subscribe<nav_msgs::Odometry>(
      topics.odometry, 10, [this](const nav_msgs::OdometryConstPtr& message) {
        const auto& pose = message->pose.pose;
        const auto& q = pose.orientation;
        received_odometry(pose.position.x, pose.position.y, q.x, q.y, q.z, q.w);
      });
  if (!topics.operator_cmd_vel.empty())
    node_->operator_cmd_vel = node_->handle.subscribe<geometry_msgs::Twist>(
        topics.operator_cmd_vel, 10, [this](const geometry_msgs::TwistConstPtr& twist) {
          received_operator(twist->linear.x, twist->angular.z);
        });
  if (!topics.teach_stop.empty())
    node_->teach_stop = node_->handle.subscribe<std_msgs::Bool>(
        topics.teach_stop, 10,
        [this](const std_msgs::BoolConstPtr& stop) { received_teach_stop(stop->data); });
  if (settings().debug.enabled)
    debug_ = std::make_unique<DebugPublisher>(node_->handle, settings());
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

void Ros1Backend::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt))
    throw Error("ros1 robot: advance() needs a time step > 0 s, got " + std::to_string(dt));
  if (!ros::ok()) throw Error("ros1 robot: roscpp shut down (the master went away?)");
  ros::spinOnce();
}

void Ros1Backend::command_velocity(const Velocity& velocity) {
  if (!std::isfinite(velocity.linear) || !std::isfinite(velocity.angular))
    throw Error("ros1 robot: refusing to send a non-finite velocity command to " +
                settings().topics.cmd_vel);
  geometry_msgs::Twist twist;
  twist.linear.x = velocity.linear;
  twist.angular.z = velocity.angular;
  node_->cmd_vel.publish(twist);
}

std::string Ros1Backend::describe_input(const std::string& input) const {
  const auto of = [&](const ros::Subscriber& subscriber, const std::string& topic,
                      const char* type) {
    return describe(input, topic, type, subscriber ? int(subscriber.getNumPublishers()) : 0);
  };
  const auto& topics = settings().topics;
  if (input == "odometry") return of(node_->odometry, topics.odometry, "nav_msgs/Odometry");
  if (input == "camera") return of(node_->image, topics.image, "sensor_msgs/Image");
  if (input == "operator" && !topics.operator_cmd_vel.empty())
    return of(node_->operator_cmd_vel, topics.operator_cmd_vel, "geometry_msgs/Twist");
  return input;
}

}  // namespace bearnav::ros1
