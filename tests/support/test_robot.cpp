#include "test_robot.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include "bearnav/synthetic.hpp"
#include "test_support.hpp"

namespace bearnav::test {

PanoramaRobot::PanoramaRobot(double heading, double teach_seconds)
    : teach_seconds_(teach_seconds),
      panorama_(synthetic_pair(cv::Size(1600, kHeight), 0, 7).map),
      theta_(heading) {}

void PanoramaRobot::command(double linear, double angular, double now) {
  linear_ = linear;
  angular_ = angular;
  heard_ = now;
  ++commands_;
}

void PanoramaRobot::advance_to(double now) {
  const double dt = started_ ? now - last_ : 0.0;
  started_ = true;
  last_ = now;
  const bool fresh = commands_ > 0 && now - heard_ < 0.5;
  const double v = fresh ? linear_ : 0.0, w = fresh ? angular_ : 0.0;
  x_ += v * std::cos(theta_) * dt;
  y_ += v * std::sin(theta_) * dt;
  theta_ += w * dt;
}

std::vector<std::uint8_t> PanoramaRobot::view() const {
  const double focal = kWidth / 2.0 / std::tan(kHfovDeg * M_PI / 360.0);
  // Turned left by theta, the panorama moves right by f tan(theta).
  const int left = int(std::lround(panorama_.cols / 2 - kWidth / 2 - focal * std::tan(theta_)));
  std::vector<std::uint8_t> pixels(std::size_t(kWidth) * kHeight);
  for (int r = 0; r < kHeight; ++r)
    for (int c = 0; c < kWidth; ++c)
      pixels[std::size_t(r) * kWidth + c] =
          panorama_.at<unsigned char>(r, std::clamp(left + c, 0, panorama_.cols - 1));
  return pixels;
}

double PanoramaRobot::operator_speed(double elapsed) const {
  return elapsed > 1.0 && elapsed < 1.0 + teach_seconds_ ? 0.3 : 0.0;
}

bool PanoramaRobot::teach_over(double elapsed) const { return elapsed > 1.5 + teach_seconds_; }

void TestRobotReport::write(const std::filesystem::path& file) const {
  const std::string temp = file.string() + ".tmp";
  std::ofstream(temp) << commands << " " << linear << " " << angular << " " << theta << " " << x
                      << " " << votes << " " << conclusive_votes << " " << pictures << "\n";
  std::rename(temp.c_str(), file.c_str());
}

TestRobotReport TestRobotReport::read(const std::filesystem::path& file) {
  TestRobotReport r;
  std::ifstream(file) >> r.commands >> r.linear >> r.angular >> r.theta >> r.x >> r.votes >>
      r.conclusive_votes >> r.pictures;
  return r;
}

TestRobotReport report_of(const PanoramaRobot& robot) {
  TestRobotReport report;
  report.commands = robot.commands();
  report.linear = robot.linear();
  report.angular = robot.angular();
  report.theta = robot.theta();
  report.x = robot.x();
  return report;
}

std::filesystem::path write_test_robot_config(const std::filesystem::path& dir,
                                              const std::string& backend, nlohmann::json params,
                                              bool debug) {
  params["camera"] = {{"width", PanoramaRobot::kWidth},
                      {"height", PanoramaRobot::kHeight},
                      {"hfov_deg", PanoramaRobot::kHfovDeg}};
  params["debug"] = {{"enabled", debug}};
  const nlohmann::json config = {{"feature", {{"detector", "orb"}}},
                                 {"robot", {{"name", backend}, {"params", params}}},
                                 {"map", {{"fsync", false}}},
                                 {"safety", {{"sensor_timeout", 1.5}}}};
  const auto file = dir / (backend + (debug ? "-debug.json" : ".json"));
  std::ofstream(file) << config.dump(2);
  return file;
}

std::string bearnav_command(const std::string& arguments) {
  return (bin_dir() / "bearnav").string() + " " + arguments;
}

ChildProcess::ChildProcess(std::vector<std::string> command) {
  pid_ = fork();
  if (pid_ == 0) {
    std::vector<char*> args;
    for (std::string& word : command) args.push_back(word.data());
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
}

int ChildProcess::wait(double seconds) {
  if (pid_ <= 0) return -1;
  int status = 0;
  for (int i = 0; i < seconds * 10; ++i) {
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return -1;
}

ChildProcess::~ChildProcess() {
  if (pid_ <= 0) return;
  kill(pid_, SIGINT);
  if (wait(5.0) >= 0 || pid_ <= 0) return;
  kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
}

}  // namespace bearnav::test
