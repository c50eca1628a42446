#include <gtest/gtest.h>

#include "bearnav/config.hpp"
#include "bearnav/error.hpp"
#include "bearnav/ros_debug.hpp"
#include "bearnav/ros_robot.hpp"

namespace bearnav {
namespace {

nlohmann::json params(const nlohmann::json& user, const std::string& own = "") {
  const auto defaults =
      nlohmann::json::parse(ros_robot_default_params(own), nullptr, true, /*ignore_comments=*/true);
  return merge_checked(defaults, user, "");
}

TEST(RosRobotSettings, DefaultsReadTheSameForRos1AndRos2) {
  for (const RosVersion version : {RosVersion::One, RosVersion::Two}) {
    const RosRobotSettings s = read_ros_robot_settings(params(nlohmann::json::object()), version);
    EXPECT_EQ(s.topics.image, "/camera/image_raw");
    EXPECT_EQ(s.topics.odometry, "/odom");
    EXPECT_EQ(s.topics.cmd_vel, "/cmd_vel");
    EXPECT_EQ(s.topics.operator_cmd_vel, "/joy_cmd_vel");
    EXPECT_EQ(s.topics.teach_stop, "/teach_stop");
    EXPECT_FALSE(s.debug.enabled);
    EXPECT_EQ(s.debug.image, "/bearnav/match_image");
    EXPECT_EQ(s.debug.vote, "/bearnav/vote");
    EXPECT_EQ(s.camera.width, 640);
    EXPECT_NEAR(s.camera.horizontal_fov_rad, M_PI / 3, 1e-12);
    EXPECT_EQ(s.operator_timeout, 0.5);
    EXPECT_EQ(s.distance_deadband, 0.01);
    EXPECT_EQ(s.limits.max_linear, 0.5);
  }
}

TEST(RosRobotSettings, TheNamespaceGoesInFrontOfEveryTopicAndOffTopicsStayOff) {
  const RosRobotSettings s = read_ros_robot_settings(
      params({{"namespace", "/robot1"},
              {"topics", {{"teach_stop", ""}}},
              {"debug", {{"enabled", true}}}}),
      RosVersion::Two);
  EXPECT_EQ(s.topics.odometry, "/robot1/odom");
  EXPECT_EQ(s.topics.teach_stop, "");
  EXPECT_TRUE(s.debug.enabled);
  EXPECT_EQ(s.debug.vote, "/robot1/bearnav/vote");
}

TEST(RosRobotSettings, OwnMembersComeFirstAndStayTheCallers) {
  const auto merged = params({{"domain_id", 7}}, R"("domain_id": 0,)");
  EXPECT_EQ(merged.at("domain_id"), 7);
  EXPECT_NO_THROW(read_ros_robot_settings(merged, RosVersion::Two));
}

std::string pointer_of(const nlohmann::json& user, RosVersion version) {
  try {
    read_ros_robot_settings(params(user), version);
    return "accepted";
  } catch (const ParamError& e) {
    return e.pointer();
  }
}

TEST(RosRobotSettings, BadValuesAreParamErrorsNamingTheKey) {
  for (const RosVersion v : {RosVersion::One, RosVersion::Two}) {
    EXPECT_EQ(pointer_of({{"namespace", "robot1"}}, v), "/namespace");
    EXPECT_EQ(pointer_of({{"topics", {{"odometry", "odom"}}}}, v), "/topics/odometry");
    EXPECT_EQ(pointer_of({{"topics", {{"image", "/camera//image"}}}}, v), "/topics/image");
    EXPECT_EQ(pointer_of({{"topics", {{"image", "/camera/"}}}}, v), "/topics/image");
    EXPECT_EQ(pointer_of({{"topics", {{"cmd_vel", ""}}}}, v), "/topics/cmd_vel");
    EXPECT_EQ(pointer_of({{"topics", {{"operator_cmd_vel", "/cmd_vel"}}}}, v),
              "/topics/operator_cmd_vel");
    EXPECT_EQ(pointer_of({{"debug", {{"vote", ""}}}}, v), "/debug/vote");
    EXPECT_EQ(pointer_of({{"debug", {{"image", "/a-b"}}}}, v), "/debug/image");
    EXPECT_EQ(pointer_of({{"camera", {{"width", 0}}}}, v), "/camera/width");
    EXPECT_EQ(pointer_of({{"operator_timeout", 0}}, v), "/operator_timeout");
    EXPECT_EQ(pointer_of({{"distance_deadband", -0.1}}, v), "/distance_deadband");
    EXPECT_EQ(pointer_of({{"limits", {{"max_linear", 0}}}}, v), "/limits/max_linear");
  }
  // ROS 1 names may have tokens that start with a digit; ROS 2 names may not.
  EXPECT_EQ(pointer_of({{"topics", {{"teach_stop", "/cam/2fast"}}}}, RosVersion::One), "accepted");
  EXPECT_EQ(pointer_of({{"topics", {{"teach_stop", "/cam/2fast"}}}}, RosVersion::Two),
            "/topics/teach_stop");
}

TEST(RosDebug, TheVoteIsSevenNumbersInTheDocumentedOrder) {
  TelemetryRecord r;
  r.shift_px = -3.5;
  r.votes = 21;
  r.conclusive = true;
  r.bearing_rad = 0.25;
  r.correction = -0.5;
  r.distance = 12.0;
  r.map_index = 9;
  EXPECT_EQ(ros_debug_vote(r), (std::vector<float>{-3.5f, 21.f, 1.f, 0.25f, -0.5f, 12.f, 9.f}));
  r.conclusive = false;
  EXPECT_EQ(ros_debug_vote(r)[2], 0.f);
}

TEST(RosDebug, APictureOnlyForAlignedSteps) {
  StepSnapshot snapshot;
  snapshot.image = cv::Mat(240, 320, CV_8UC1, cv::Scalar(80));
  EXPECT_TRUE(ros_debug_picture(snapshot).empty());
  AlignResult aligned;
  aligned.vote.scores = {0, 2, 9, 3};
  snapshot.aligned = &aligned;
  const cv::Mat picture = ros_debug_picture(snapshot);
  EXPECT_EQ(picture.type(), CV_8UC3);
  EXPECT_EQ(picture.cols, 320);
  EXPECT_GT(picture.rows, 480);
  EXPECT_TRUE(picture.isContinuous());
}

}  // namespace
}  // namespace bearnav
