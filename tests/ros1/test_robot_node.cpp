// A ROS 1 robot for the ros1 backend's tests: the test PanoramaRobot behind /cmd_vel, /odom at
// 50 Hz, /camera/image_raw at 10 Hz and, while teaching, the operator's /joy_cmd_vel and
// /teach_stop. Counts bearnav's debug topics and writes what it saw to a result file as it goes.
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float32MultiArray.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "test_robot.hpp"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s teach|repeat|silent-odometry HEADING TEACH_SECONDS RESULT\n", argv[0]);
    return 2;
  }
  const std::string mode = argv[1];
  bearnav::test::PanoramaRobot robot(std::stod(argv[2]), std::stod(argv[3]));
  const std::string result_file = argv[4];
  ros::init(argc, argv, "test_robot", ros::init_options::NoRosout);
  ros::NodeHandle node;
  ros::Publisher odom = node.advertise<nav_msgs::Odometry>("/odom", 10);
  ros::Publisher camera = node.advertise<sensor_msgs::Image>("/camera/image_raw", 2);
  ros::Publisher teleop = node.advertise<geometry_msgs::Twist>("/joy_cmd_vel", 10);
  ros::Publisher teach_stop = node.advertise<std_msgs::Bool>("/teach_stop", 10);
  ros::Subscriber cmd_vel = node.subscribe<geometry_msgs::Twist>(
      "/cmd_vel", 10, [&](const geometry_msgs::TwistConstPtr& twist) {
        robot.command(twist->linear.x, twist->angular.z, ros::Time::now().toSec());
      });

  // bearnav's debug output, when it publishes any.
  int votes = 0, conclusive_votes = 0, pictures = 0;
  ros::Subscriber vote = node.subscribe<std_msgs::Float32MultiArray>(
      "/bearnav/vote", 10, [&](const std_msgs::Float32MultiArrayConstPtr& message) {
        ++votes;
        if (message->data.size() == 7 && message->data[2] == 1.f) ++conclusive_votes;
      });
  ros::Subscriber picture = node.subscribe<sensor_msgs::Image>(
      "/bearnav/match_image", 2, [&](const sensor_msgs::ImageConstPtr& image) {
        if (image->width > 0 && image->data.size() == std::size_t(image->step) * image->height)
          ++pictures;
      });

  using bearnav::test::PanoramaRobot;
  ros::Rate rate(50);
  const ros::Time start = ros::Time::now();
  int step = 0;
  while (ros::ok()) {
    ros::spinOnce();
    const ros::Time now = ros::Time::now();
    robot.advance_to(now.toSec());
    const double elapsed = (now - start).toSec();
    if (!(mode == "silent-odometry" && elapsed > 2.0)) {
      nav_msgs::Odometry o;
      o.header.stamp = now;
      o.pose.pose.position.x = robot.x();
      o.pose.pose.position.y = robot.y();
      o.pose.pose.orientation.z = std::sin(robot.theta() / 2);
      o.pose.pose.orientation.w = std::cos(robot.theta() / 2);
      odom.publish(o);
    }
    if (step % 5 == 0) {
      sensor_msgs::Image image;
      image.header.stamp = now;
      image.width = PanoramaRobot::kWidth;
      image.height = PanoramaRobot::kHeight;
      image.encoding = "mono8";
      image.step = PanoramaRobot::kWidth;
      image.data = robot.view();
      camera.publish(image);
    }
    if (mode == "teach") {
      geometry_msgs::Twist operator_twist;
      operator_twist.linear.x = robot.operator_speed(elapsed);
      teleop.publish(operator_twist);
      if (robot.teach_over(elapsed)) {
        std_msgs::Bool stop;
        stop.data = true;
        teach_stop.publish(stop);
      }
    }
    if (step % 10 == 0) {
      auto report = bearnav::test::report_of(robot);
      report.votes = votes;
      report.conclusive_votes = conclusive_votes;
      report.pictures = pictures;
      report.write(result_file);
    }
    ++step;
    rate.sleep();
  }
  return 0;
}
