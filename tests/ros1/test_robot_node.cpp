// A ROS 1 robot for the ros1 backend's tests: a unicycle that follows /cmd_vel (zero when it has
// not heard one for 0.5 s), publishes /odom and a camera that sees a distant panorama (the view
// depends on the heading only), and while teaching plays an operator who drives straight ahead
// and then publishes /teach_stop. Writes what it received to a result file as it goes.
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float32MultiArray.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "bearnav/synthetic.hpp"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s teach|repeat|silent-odometry HEADING TEACH_SECONDS RESULT\n", argv[0]);
    return 2;
  }
  const std::string mode = argv[1];
  double theta = std::stod(argv[2]);
  const double teach_seconds = std::stod(argv[3]);
  const std::string result_file = argv[4];
  ros::init(argc, argv, "test_robot", ros::init_options::NoRosout);
  ros::NodeHandle node;
  ros::Publisher odom = node.advertise<nav_msgs::Odometry>("/odom", 10);
  ros::Publisher camera = node.advertise<sensor_msgs::Image>("/camera/image_raw", 2);
  ros::Publisher teleop = node.advertise<geometry_msgs::Twist>("/joy_cmd_vel", 10);
  ros::Publisher teach_stop = node.advertise<std_msgs::Bool>("/teach_stop", 10);
  geometry_msgs::Twist command;
  ros::Time heard;
  int commands = 0;
  ros::Subscriber cmd_vel = node.subscribe<geometry_msgs::Twist>(
      "/cmd_vel", 10, [&](const geometry_msgs::TwistConstPtr& twist) {
        command = *twist;
        heard = ros::Time::now();
        ++commands;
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

  const int width = 320, height = 240;
  const double hfov = 60.0 * M_PI / 180.0;
  const double focal = width / 2.0 / std::tan(hfov / 2);
  const cv::Mat panorama = bearnav::synthetic_pair(cv::Size(1600, height), 0, 7).map;
  double x = 0, y = 0;
  ros::Rate rate(50);
  const ros::Time start = ros::Time::now();
  ros::Time last = start;
  int step = 0;
  while (ros::ok()) {
    ros::spinOnce();
    const ros::Time now = ros::Time::now();
    const double dt = (now - last).toSec();
    last = now;
    const double elapsed = (now - start).toSec();
    const bool fresh = commands > 0 && (now - heard).toSec() < 0.5;
    const double v = fresh ? command.linear.x : 0.0, w = fresh ? command.angular.z : 0.0;
    x += v * std::cos(theta) * dt;
    y += v * std::sin(theta) * dt;
    theta += w * dt;
    if (!(mode == "silent-odometry" && elapsed > 3.0)) {
      nav_msgs::Odometry o;
      o.header.stamp = now;
      o.pose.pose.position.x = x;
      o.pose.pose.position.y = y;
      o.pose.pose.orientation.z = std::sin(theta / 2);
      o.pose.pose.orientation.w = std::cos(theta / 2);
      odom.publish(o);
    }
    if (step % 5 == 0) {
      // Turned left by theta, the panorama moves right by f tan(theta).
      const int left = int(std::lround(panorama.cols / 2 - width / 2 - focal * std::tan(theta)));
      sensor_msgs::Image image;
      image.header.stamp = now;
      image.width = width;
      image.height = height;
      image.encoding = "mono8";
      image.step = width;
      image.data.resize(std::size_t(width) * height);
      for (int r = 0; r < height; ++r)
        for (int c = 0; c < width; ++c)
          image.data[std::size_t(r) * width + c] =
              panorama.at<unsigned char>(r, std::clamp(left + c, 0, panorama.cols - 1));
      camera.publish(image);
    }
    if (mode == "teach") {
      geometry_msgs::Twist operator_twist;
      if (elapsed > 1.0 && elapsed < 1.0 + teach_seconds) operator_twist.linear.x = 0.3;
      teleop.publish(operator_twist);
      if (elapsed > 1.5 + teach_seconds) {
        std_msgs::Bool stop;
        stop.data = true;
        teach_stop.publish(stop);
      }
    }
    if (step % 10 == 0) {
      const std::string temp = result_file + ".tmp";
      std::ofstream(temp) << commands << " " << command.linear.x << " " << command.angular.z
                          << " " << theta << " " << x << " " << votes << " " << conclusive_votes
                          << " " << pictures << "\n";
      std::rename(temp.c_str(), result_file.c_str());
    }
    ++step;
    rate.sleep();
  }
  return 0;
}
