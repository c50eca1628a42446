#pragma once
#include <chrono>
#include <thread>

#include "bearnav/robot.hpp"

namespace bearnav::detail {

// Moves the robot's time on by one control period per step. A simulated backend runs as fast as
// the engine can go; a live one is held to the wall clock.
class ControlClock {
 public:
  ControlClock(RobotBackend& robot, double period)
      : robot_(robot),
        period_(period),
        next_(std::chrono::steady_clock::now()),
        step_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(period))) {}

  void step() {
    if (!robot_.simulated()) {
      next_ += step_;
      std::this_thread::sleep_until(next_);
    }
    robot_.advance(period_);
    elapsed_ += period_;
  }
  double elapsed() const { return elapsed_; }

 private:
  RobotBackend& robot_;
  double period_;
  std::chrono::steady_clock::time_point next_;
  std::chrono::steady_clock::duration step_;
  double elapsed_ = 0.0;
};

}  // namespace bearnav::detail
