#pragma once
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace bearnav::test {

// The robot that the ROS test robots play (ROS 1 through roscpp, ROS 2 through Fast DDS), so that
// both backends face the same world: a unicycle that follows the last velocity command (zero once
// none came for 0.5 s), whose camera sees a distant panorama (the view depends on the heading
// only), and, while teaching, an operator who drives straight ahead and then ends the teach.
class PanoramaRobot {
 public:
  static constexpr int kWidth = 320;
  static constexpr int kHeight = 240;
  static constexpr double kHfovDeg = 60.0;

  // `teach_seconds`: how long the operator drives forward, starting 1 s in.
  PanoramaRobot(double heading, double teach_seconds);

  // A velocity command heard at `now` (seconds on any clock that advance_to also uses).
  void command(double linear, double angular, double now);
  // Moves on to `now` along the command in force.
  void advance_to(double now);
  // The camera's mono8 frame, rows kWidth bytes apart.
  std::vector<std::uint8_t> view() const;

  // The operator's forward speed `elapsed` seconds into a teach, and whether the teach is over.
  double operator_speed(double elapsed) const;
  bool teach_over(double elapsed) const;

  double x() const { return x_; }
  double y() const { return y_; }
  double theta() const { return theta_; }
  int commands() const { return commands_; }
  double linear() const { return linear_; }
  double angular() const { return angular_; }

 private:
  double teach_seconds_;
  cv::Mat panorama_;
  double x_ = 0.0, y_ = 0.0, theta_;
  double linear_ = 0.0, angular_ = 0.0;
  int commands_ = 0;
  double heard_ = 0.0, last_ = 0.0;
  bool started_ = false;
};

// What a test robot saw, written as one line (whole, through a rename) while it runs and read
// back by the test.
struct TestRobotReport {
  int commands = 0;
  double linear = NAN, angular = NAN, theta = NAN, x = NAN;  // the last command, the pose
  int votes = 0, conclusive_votes = 0, pictures = 0;          // bearnav's debug topics
  void write(const std::filesystem::path& file) const;
  static TestRobotReport read(const std::filesystem::path& file);
};
TestRobotReport report_of(const PanoramaRobot& robot);

// A bearnav config (written into `dir`) for a teach or repeat through the ROS robot backend
// `backend` with the PanoramaRobot: ORB features, the robot's camera, the debug topics on where
// `debug`, and `params` added to the backend's (a DDS domain). The sensor timeout is generous:
// the test robots share two cores with the rest of the suite, so a late odometry message must
// not end the run.
std::filesystem::path write_test_robot_config(const std::filesystem::path& dir,
                                              const std::string& backend, nlohmann::json params,
                                              bool debug);
// The build's bearnav with `arguments`, as a command line.
std::string bearnav_command(const std::string& arguments);

// A child process (argv[0] a path), ended with SIGINT and, 5 s later, SIGKILL when destroyed.
class ChildProcess {
 public:
  explicit ChildProcess(std::vector<std::string> command);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  // Waits up to `seconds` for the child to exit by itself; its exit status, or -1.
  int wait(double seconds);

 private:
  int pid_ = -1;
};

}  // namespace bearnav::test
