// The simulated robot, through the plugin interface as the engine sees it.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bearnav/engine.hpp"
#include "bearnav/error.hpp"
#include "bearnav/robot.hpp"
#include "test_support.hpp"

namespace {

using bearnav::Pose2D;
using bearnav::RobotBackend;
using bearnav::Velocity;
using nlohmann::json;

// An ideal robot: no slip, no odometry error, so geometry can be checked exactly.
json ideal(json overrides = json::object()) {
  json params = {{"odometry",
                  {{"scale_error", 0.0}, {"distance_noise", 0.0}, {"heading_noise", 0.0},
                   {"slip", 0.0}, {"slip_noise", 0.0}}}};
  params.merge_patch(overrides);
  return params;
}

std::shared_ptr<RobotBackend> make_robot(const json& params) {
  return bearnav::test::build_registry().create_as<RobotBackend>("sim", bearnav::PluginKind::Robot,
                                                                 params);
}

void drive(RobotBackend& robot, const Velocity& velocity, double seconds, int steps) {
  robot.command_velocity(velocity);
  for (int i = 0; i < steps; ++i) robot.advance(seconds / steps);
}

double focal_px(const bearnav::CameraInfo& camera) {
  return 0.5 * camera.width / std::tan(0.5 * camera.horizontal_fov_rad);
}

// Drives the scripted operator's path to its end, as the engine does while teaching.
void teach(RobotBackend& robot, double dt) {
  for (int step = 0; step < 100000; ++step) {
    const auto command = robot.operator_command();
    ASSERT_TRUE(command.has_value());
    if (command->finished) return;
    robot.command_velocity(command->velocity);
    robot.advance(dt);
  }
  FAIL() << "the operator never finished";
}

double spread(const cv::Mat& image) {
  cv::Scalar mean, deviation;
  cv::meanStdDev(image, mean, deviation);
  return deviation[0];
}

double angle_difference(double a, double b) { return std::remainder(a - b, 2 * CV_PI); }

TEST(SimKinematics, StraightSegmentEndsWhereCommanded) {
  auto robot = make_robot(ideal());
  // Ramping up and down at the same acceleration, the distance is speed times commanded time.
  drive(*robot, {0.5, 0.0}, 4.0, 40);
  drive(*robot, {0.0, 0.0}, 2.0, 20);
  const Pose2D pose = *robot->ground_truth();
  EXPECT_NEAR(pose.x, 2.0, 1e-6);
  EXPECT_NEAR(pose.y, 0.0, 1e-9);
  EXPECT_NEAR(pose.theta, 0.0, 1e-9);
  EXPECT_NEAR(robot->odometry()->distance, 2.0, 1e-6);
  EXPECT_NEAR(robot->odometry()->pose.x, 2.0, 1e-6);
}

TEST(SimKinematics, CircleClosesOnItself) {
  auto robot = make_robot(ideal());
  // 1 m radius; the acceleration ramps keep the curvature, so the track is the circle itself.
  const double period = 2 * CV_PI / 0.3;
  drive(*robot, {0.3, 0.3}, period, 200);
  drive(*robot, {0.0, 0.0}, 1.0, 10);
  const Pose2D pose = *robot->ground_truth();
  EXPECT_NEAR(pose.x, 0.0, 1e-4);
  EXPECT_NEAR(pose.y, 0.0, 1e-4);
  EXPECT_NEAR(pose.theta, 2 * CV_PI, 1e-4);
  EXPECT_NEAR(robot->odometry()->distance, 2 * CV_PI, 1e-4);
}

TEST(SimKinematics, OdometryDriftGrowsWithScaleError) {
  std::vector<double> drift;
  for (const double scale_error : {0.0, 0.02, 0.05}) {
    auto robot = make_robot(ideal({{"odometry", {{"scale_error", scale_error}}}}));
    drive(*robot, {0.5, 0.0}, 10.0, 100);
    drive(*robot, {0.0, 0.0}, 1.0, 10);
    const Pose2D truth = *robot->ground_truth();
    EXPECT_NEAR(truth.x, 5.0, 1e-6) << "the odometry error must not move the robot";
    drift.push_back(std::hypot(robot->odometry()->pose.x - truth.x, robot->odometry()->pose.y - truth.y));
  }
  EXPECT_LT(drift[0], 1e-6);
  EXPECT_NEAR(drift[1], 0.10, 1e-4);
  EXPECT_NEAR(drift[2], 0.25, 1e-4);
}

TEST(SimKinematics, HeadingNoiseMakesOdometryDriftButNotTheRobot) {
  auto robot = make_robot(ideal({{"odometry", {{"heading_noise", 0.05}}}}));
  drive(*robot, {0.5, 0.0}, 20.0, 200);
  EXPECT_NEAR(robot->ground_truth()->y, 0.0, 1e-9);
  EXPECT_GT(std::abs(robot->odometry()->pose.y), 0.01);
}

TEST(SimKinematics, TravelledDistanceDoesNotGrowWhileStopped) {
  auto robot = make_robot(json::object());  // the default, noisy odometry
  drive(*robot, {0.4, 0.2}, 3.0, 30);
  drive(*robot, {0.0, 0.0}, 1.0, 10);
  const auto stopped = *robot->odometry();
  const Pose2D truth = *robot->ground_truth();
  ASSERT_GT(stopped.distance, 0.8);
  drive(*robot, {0.0, 0.0}, 30.0, 300);
  EXPECT_EQ(robot->odometry()->distance, stopped.distance);
  EXPECT_EQ(robot->odometry()->pose.x, stopped.pose.x);
  EXPECT_EQ(robot->ground_truth()->x, truth.x);
  EXPECT_GT(robot->odometry()->stamp, stopped.stamp + 29.9);
}

TEST(SimKinematics, SpeedAndAccelerationLimitsHold) {
  auto robot = make_robot(ideal({{"limits",
                                  {{"max_linear", 0.8}, {"max_angular", 1.5},
                                   {"max_linear_accel", 0.5}, {"max_angular_accel", 2.0}}}}));
  robot->command_velocity({5.0, 10.0});
  double previous_distance = 0.0;
  double previous_theta = 0.0;
  double previous_speed = 0.0;
  const double dt = 0.05;
  double top_speed = 0.0;
  for (int i = 0; i < 100; ++i) {
    robot->advance(dt);
    const double speed = (robot->odometry()->distance - previous_distance) / dt;
    const double turn_rate = (robot->ground_truth()->theta - previous_theta) / dt;
    EXPECT_LE(speed, 0.8 + 1e-9);
    EXPECT_LE(turn_rate, 1.5 + 1e-9);
    EXPECT_LE(speed - previous_speed, 0.5 * dt + 1e-9) << "step " << i;
    top_speed = std::max(top_speed, speed);
    previous_distance = robot->odometry()->distance;
    previous_theta = robot->ground_truth()->theta;
    previous_speed = speed;
  }
  EXPECT_GT(top_speed, 0.79) << "the robot should reach its top speed in 5 s";
}

TEST(SimRobot, StartsAtTheOffsetWhileOdometryStartsAtZero) {
  auto robot = make_robot(ideal({{"start_offset", {{"x", 0.9}, {"y", 0.8}, {"theta", 0.1}}}}));
  EXPECT_DOUBLE_EQ(robot->ground_truth()->x, 0.9);
  EXPECT_DOUBLE_EQ(robot->ground_truth()->y, 0.8);
  EXPECT_DOUBLE_EQ(robot->ground_truth()->theta, 0.1);
  EXPECT_EQ(robot->odometry()->pose.x, 0.0);
  EXPECT_EQ(robot->odometry()->distance, 0.0);
  EXPECT_TRUE(robot->simulated());
}

TEST(SimRobot, CameraInfoComesFromTheParams) {
  auto robot = make_robot({{"camera", {{"width", 400}, {"height", 300}, {"hfov_deg", 60.0}}}});
  const auto camera = robot->camera_info();
  EXPECT_EQ(camera.width, 400);
  EXPECT_EQ(camera.height, 300);
  EXPECT_NEAR(camera.horizontal_fov_rad, CV_PI / 3, 1e-12);
  const cv::Mat image = robot->camera_frame().image;
  EXPECT_EQ(image.size(), cv::Size(400, 300));
  EXPECT_EQ(image.type(), CV_8UC1);
}

// Scenery shifts by focal_px * angle when the robot turns on the spot. Measured on the central
// half of the image, where the pinhole's tan() is linear to within 0.5%.
TEST(SimCamera, TurningShiftsTheImageByFocalTimesAngle) {
  for (const double turn_rate : {0.2, -0.3}) {
    auto robot = make_robot(ideal({{"start_offset", {{"x", 0.0}, {"y", 0.0}, {"theta", 0.7}}}}));
    const cv::Mat before = robot->camera_frame().image;
    const double theta_before = robot->ground_truth()->theta;
    drive(*robot, {0.0, turn_rate}, 0.2, 2);
    drive(*robot, {0.0, 0.0}, 0.5, 5);
    const double turned = robot->ground_truth()->theta - theta_before;
    ASSERT_NEAR(robot->ground_truth()->x, 0.0, 1e-12) << "a turn on the spot must not move it";
    const double expected = focal_px(robot->camera_info()) * turned;
    ASSERT_GT(std::abs(expected), 10.0) << "the test needs a shift well above a pixel";
    ASSERT_LT(std::abs(expected), 0.1 * before.cols) << "keep 90% overlap";

    const cv::Mat after = robot->camera_frame().image;
    const cv::Rect centre(before.cols / 4, 0, before.cols / 2, before.rows);
    cv::Mat first, second, window;
    before(centre).convertTo(first, CV_64F);
    after(centre).convertTo(second, CV_64F);
    cv::createHanningWindow(window, first.size(), CV_64F);
    const cv::Point2d shift = cv::phaseCorrelate(first, second, window);
    // Turning left (counter-clockwise) moves the scene to the right in the image.
    EXPECT_NEAR(shift.x, expected, 1.0) << "turned " << turned << " rad";
    EXPECT_NEAR(shift.y, 0.0, 0.5);
  }
}

TEST(SimCamera, FramesAlongThePathAreRichInFeatures) {
  auto robot = make_robot(ideal());
  auto orb = cv::ORB::create(1000);
  auto agast = cv::AgastFeatureDetector::create(10);
  int frames = 0;
  while (!robot->operator_command()->finished) {
    robot->command_velocity(robot->operator_command()->velocity);
    robot->advance(0.1);
    if (++frames % 30 != 0) continue;  // every ~0.9 m along the 10 m oval
    const cv::Mat image = robot->camera_frame().image;
    std::vector<cv::KeyPoint> orb_points, agast_points;
    orb->detect(image, orb_points);
    agast->detect(image, agast_points);
    EXPECT_GT(orb_points.size(), 200u) << "at " << robot->odometry()->distance << " m";
    EXPECT_GT(agast_points.size(), 200u) << "at " << robot->odometry()->distance << " m";
  }
  EXPECT_GT(frames, 300);
}

TEST(SimCamera, SameSeedRendersTheSameImageAndAnotherSeedAnother) {
  const json moved = {{"start_offset", {{"x", 0.3}, {"y", -0.2}, {"theta", 0.4}}}};
  const cv::Mat first = make_robot(moved)->camera_frame().image;
  const cv::Mat again = make_robot(moved)->camera_frame().image;
  json other = moved;
  other["world"]["seed"] = 2;
  const cv::Mat elsewhere = make_robot(other)->camera_frame().image;
  EXPECT_EQ(cv::norm(first, again, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(first, elsewhere, cv::NORM_L1) / first.total(), 10.0);
}

TEST(SimCamera, NightIsDarkAndLitAlongTheHeadlight) {
  const cv::Mat day = make_robot(json::object())->camera_frame().image;
  const cv::Mat night = make_robot({{"appearance", {{"night", true}}}})->camera_frame().image;
  EXPECT_LT(cv::mean(night)[0], 0.6 * cv::mean(day)[0]);
  // The near ground straight ahead is in the beam; the far scenery and sky at the top are not.
  const cv::Rect beam(day.cols / 3, day.rows - 20, day.cols / 3, 20);
  const cv::Rect beyond(0, 0, day.cols, 20);
  const double lit = cv::mean(night(beam))[0] / cv::mean(day(beam))[0];
  const double dark = cv::mean(night(beyond))[0] / cv::mean(day(beyond))[0];
  EXPECT_GT(lit, 1.0);
  EXPECT_LT(dark, 0.3);
}

TEST(SimCamera, AppearanceChangesTheImageAsConfigured) {
  const cv::Mat plain = make_robot(json::object())->camera_frame().image;
  const cv::Mat brighter =
      make_robot({{"appearance", {{"brightness", 20.0}}}})->camera_frame().image;
  EXPECT_NEAR(cv::mean(brighter)[0] - cv::mean(plain)[0], 20.0, 2.0);
  const cv::Mat flatter = make_robot({{"appearance", {{"contrast", 0.5}}}})->camera_frame().image;
  EXPECT_NEAR(spread(flatter) / spread(plain), 0.5, 0.02);

  const auto sharpness = [](const cv::Mat& image) {
    cv::Mat laplacian;
    cv::Laplacian(image, laplacian, CV_32F);
    return spread(laplacian);
  };
  const cv::Mat blurred = make_robot({{"appearance", {{"blur", 2.0}}}})->camera_frame().image;
  EXPECT_LT(sharpness(blurred), 0.5 * sharpness(plain));

  const cv::Mat noisy = make_robot({{"appearance", {{"noise", 10.0}}}})->camera_frame().image;
  cv::Mat difference;
  cv::subtract(noisy, plain, difference, cv::noArray(), CV_32F);
  EXPECT_NEAR(spread(difference), 10.0, 1.5);

  // Without objects only sky and ground are left: the top rows are a smooth gradient.
  const cv::Mat empty = make_robot({{"appearance", {{"removed_fraction", 1.0}}}})->camera_frame().image;
  EXPECT_LT(sharpness(empty(cv::Rect(0, 0, empty.cols, empty.rows / 3))), 1.0);
  EXPECT_GT(sharpness(plain(cv::Rect(0, 0, plain.cols, plain.rows / 3))), 10.0);
  const cv::Mat some_moved =
      make_robot({{"appearance", {{"moved_fraction", 0.5}}}})->camera_frame().image;
  EXPECT_GT(cv::norm(some_moved, plain, cv::NORM_L1) / plain.total(), 5.0);
}

TEST(SimCamera, TexturesComeFromTheNamedImageFolder) {
  const bearnav::test::TempDir folder;
  ASSERT_TRUE(cv::imwrite((folder.path() / "black.png").string(), cv::Mat(64, 96, CV_8U, cv::Scalar(0))));
  const auto black_fraction = [](const cv::Mat& image) {
    return 1.0 - cv::countNonZero(image) / double(image.total());
  };
  const cv::Mat procedural = make_robot(json::object())->camera_frame().image;
  const cv::Mat loaded =
      make_robot({{"world", {{"texture_folder", folder.path().string()}}}})->camera_frame().image;
  // Sky and ground are never black, so black pixels are the walls of the loaded image.
  EXPECT_LT(black_fraction(procedural), 0.01);
  EXPECT_GT(black_fraction(loaded), 0.1);
}

TEST(SimCamera, RendersOnlyWhenThePoseChanged) {
  auto robot = make_robot({{"appearance", {{"noise", 5.0}}}});
  const cv::Mat first = robot->camera_frame().image;
  // Fresh sensor noise would make a second render differ; the cached frame does not.
  EXPECT_EQ(cv::norm(first, robot->camera_frame().image, cv::NORM_L1), 0.0);
  drive(*robot, {0.3, 0.0}, 0.2, 2);
  EXPECT_GT(cv::norm(first, robot->camera_frame().image, cv::NORM_L1), 0.0);
}

struct ShippedPath {
  const char* name;
  double length;
};
void PrintTo(const ShippedPath& path, std::ostream* out) { *out << path.name; }

class SimOperator : public testing::TestWithParam<ShippedPath> {};

TEST_P(SimOperator, ReplaysTheClosedLoop) {
  auto robot = make_robot(ideal({{"path", GetParam().name}}));
  teach(*robot, 0.1);
  const Pose2D end = *robot->ground_truth();
  // Within 1%: the robot rounds the sharp corners of the square a little.
  EXPECT_NEAR(robot->odometry()->distance, GetParam().length, 0.01 * GetParam().length);
  EXPECT_NEAR(end.y, 0.0, 0.01) << "the robot follows the path, not beside it";
  EXPECT_NEAR(end.x, 0.0, 0.035) << "a loop ends where it started";
  EXPECT_NEAR(angle_difference(end.theta, 0.0), 0.0, 0.01);
}

INSTANTIATE_TEST_SUITE_P(Paths, SimOperator,
                         testing::Values(ShippedPath{"oval", 10.0}, ShippedPath{"lemniscate", 17.0},
                                         ShippedPath{"square", 10.0}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(SimOperatorInline, FollowsInlineSegmentsAndFinishes) {
  const json path = json::array({{{"linear", 0.5}, {"angular", 0.0}, {"length", 1.0}},
                                 {{"linear", 0.25}, {"angular", 0.25}, {"length", CV_PI / 2}}});
  auto robot = make_robot(ideal({{"path", path}}));
  EXPECT_NEAR(robot->operator_command()->velocity.linear, 0.5, 1e-12);
  teach(*robot, 0.05);
  // A straight metre, then a quarter circle of 1 m radius to the left.
  const Pose2D end = *robot->ground_truth();
  EXPECT_NEAR(end.x, 2.0, 0.03);
  EXPECT_NEAR(end.y, 1.0, 0.03);
  EXPECT_NEAR(end.theta, CV_PI / 2, 0.02);
  EXPECT_EQ(robot->operator_command()->velocity.linear, 0.0);
}

// The engine teaches the square as the experiments do (odometry drift, systematic slip, no random
// slip), then replays the profile alone on other runs of the same robot, whose odometry noise puts
// the control steps at other distances along the profile: the turns of the profile, not the
// operator's corrections, must bring the robot once around and back to the start.
TEST(SimTaughtProfile, SquareTurnsOnceAroundAndCloses) {
  const bearnav::PluginRegistry& registry = bearnav::test::build_registry();
  bearnav::test::TempDir temp;
  const json taught = {{"path", "square"}, {"odometry", {{"slip_noise", 0.0}}}};
  const auto config = [&](const json& robot) {
    return bearnav::Config::from_json(
        {{"robot", {{"name", "sim"}, {"params", robot}}}, {"map", {{"fsync", false}}}},
        "sim test (square)");
  };
  bearnav::teach_from_config(config(taught), registry, temp.path() / "square");
  const bearnav::Map map = bearnav::Map::load(temp.path() / "square");
  // The repeat looks the profile up by distance once per control step, so a turn may start or end
  // one step (0.1 s, 6 degrees at 1 rad/s) off: each run within that, the runs together without a
  // bias, and the corners that much off shift the end by a few decimetres at most.
  constexpr double kOneStepOfTurn = 0.12;  // rad
  double heading_sum = 0.0;
  const std::vector<int> seeds = {2, 3, 7, 10};
  for (const int seed : seeds) {
    json replayed = taught;
    replayed["noise_seed"] = seed;
    bearnav::RepeatSettings settings = bearnav::repeat_settings(config(replayed));
    settings.mode = bearnav::RepeatMode::ProfileOnly;
    settings.traversals = 1;
    const bearnav::RepeatResult result =
        bearnav::repeat_from_config(config(replayed), registry, map, settings);
    ASSERT_EQ(result.loops.size(), 1u);
    const Pose2D end = *result.loops.front().ground_truth;
    EXPECT_NEAR(end.theta, 2 * CV_PI, kOneStepOfTurn) << "noise seed " << seed;
    EXPECT_LT(std::hypot(end.x, end.y), 0.3) << "noise seed " << seed;
    heading_sum += end.theta;
  }
  EXPECT_NEAR(heading_sum / seeds.size(), 2 * CV_PI, 0.04);
}

void expect_param_error(const json& params, const std::string& pointer) {
  try {
    make_robot(params);
    ADD_FAILURE() << "accepted " << params.dump();
  } catch (const bearnav::ParamError& e) {
    EXPECT_EQ(e.pointer(), pointer) << e.what();
  }
}

TEST(SimParams, BadValuesNameTheirKey) {
  expect_param_error({{"camera", {{"hfov_deg", 500.0}}}}, "/camera/hfov_deg");
  expect_param_error({{"camera", {{"width", 10}}}}, "/camera/width");
  expect_param_error({{"odometry", {{"slip", -0.1}}}}, "/odometry/slip");
  expect_param_error({{"limits", {{"max_linear", 0.0}}}}, "/limits/max_linear");
  expect_param_error({{"world", {{"max_distance", 1.0}}}}, "/world/max_distance");
  expect_param_error({{"world", {{"texture_folder", "/nonexistent/textures"}}}},
                     "/world/texture_folder");
  expect_param_error({{"appearance", {{"moved_fraction", 0.7}, {"removed_fraction", 0.5}}}},
                     "/appearance/removed_fraction");
  expect_param_error({{"path", "spiral"}}, "/path");
  expect_param_error({{"path", json::array({{{"linear", 0.3}, {"angular", 0.0}, {"length", 1.0}},
                                            {{"linear", 0.3}, {"angular", 0.0}, {"length", -1.0}}})}},
                     "/path/1/length");
  expect_param_error({{"path", json::array({{{"linear", 0.0}, {"angular", 1.0}, {"length", 1.0}}})}},
                     "/path/0/linear");
}

}  // namespace
