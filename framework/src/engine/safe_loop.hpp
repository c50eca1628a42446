#pragma once
// What teach and repeat share to drive a robot safely: one owner of the robot that stops it on
// every way out, a control clock on measured time, and the sensor watchdog.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "bearnav/engine.hpp"

namespace bearnav::detail {

// Owns the robot for one run. Every backend call goes through it (serialised by one mutex), the
// last command is clamped to the limits before it goes out, and the destructor commands zero,
// whatever ends the run: a normal end, an exception of any type, a signal's stop flag. For a live
// robot a keeper thread re-sends the last command every control period while a step runs long, so
// the base's own command timeout fires only when this process is really gone, and sends zero once
// the loop has not refreshed its command for max_overrun_periods.
class RobotGuard {
 public:
  RobotGuard(RobotBackend& robot, const SafetySettings& safety, double period);
  ~RobotGuard();
  RobotGuard(const RobotGuard&) = delete;
  RobotGuard& operator=(const RobotGuard&) = delete;

  // Clamps to the speed and acceleration limits and sends; returns what was sent.
  Velocity command(const Velocity& wanted);
  // Zero at once, not ramped down by the acceleration limit: the safe state.
  void stop();

  // Serialised access for everything else the loop asks of the backend.
  template <class Work>
  auto locked(Work&& work) -> decltype(work(std::declval<RobotBackend&>())) {
    std::lock_guard<std::mutex> lock(mutex_);
    return work(robot_);
  }
  RobotBackend& unguarded() { return robot_; }
  const VelocityLimits& limits() const { return limits_; }

 private:
  void keep_commanding();
  void send_locked(const Velocity& velocity);

  RobotBackend& robot_;
  VelocityLimits limits_;
  double period_;
  int max_overrun_periods_;
  std::mutex mutex_;
  Velocity last_sent_;
  std::chrono::steady_clock::time_point last_refresh_;
  bool keeper_running_ = false;
  std::condition_variable wake_;
  std::thread keeper_;
};

// Moves the robot's time on by one control period per step. A simulated backend runs as fast as
// the engine can go; a live one is held to the wall clock, on measured time: a step that ran past
// its period is counted as an overrun and the schedule restarts from now, so missed periods are
// absorbed instead of being paid back in a burst of commands.
class ControlClock {
 public:
  ControlClock(RobotGuard& robot, double period);
  void step();
  double elapsed() const;  // seconds of robot time since the clock started
  int overruns() const { return overruns_; }

 private:
  RobotGuard& robot_;
  bool simulated_;
  double period_;
  double start_;
  double last_advance_;
  std::chrono::steady_clock::time_point next_;
  std::chrono::steady_clock::duration step_;
  int overruns_ = 0;
};

// Waits (stepping the clock with zero commands) until the robot has reported odometry and, when
// `need_camera`, a camera frame, at most startup_timeout seconds; says once what it waits for.
// Throws Error naming the silent inputs.
void wait_for_sensors(RobotGuard& robot, ControlClock& clock, const SafetySettings& safety,
                      bool need_camera, const RunHooks& hooks);

// The odometry of this step; throws Error naming the odometry when it is older than
// sensor_timeout (the caller's guard then stops the robot).
Odometry fresh_odometry(RobotGuard& robot, const SafetySettings& safety, double* age);

// The camera frame of this step and its age; throws Error when the camera has been silent past
// camera_stop_timeout. `fresh` tells whether it is young enough to use.
CameraFrame current_frame(RobotGuard& robot, const SafetySettings& safety, double* age,
                          bool* fresh);

// Calls hooks.on_step and the robot's own observer, never letting an observer's error reach the
// loop: it is reported once through on_status and the observer is not called again.
class ObserverFanout {
 public:
  ObserverFanout(RobotBackend& robot, const RunHooks& hooks, bool teaching);
  void step(const StepSnapshot& snapshot);
  void end(const std::string& message);
  // Called from a catch handler when the run failed: one last record with the zero command the
  // guard is about to send (and the sensor ages that made it), then end() with the error.
  void stopped(TelemetryRecord last);

 private:
  const RunHooks& hooks_;
  StepObserver* robot_observer_;
  bool teaching_;
  bool hooks_failed_ = false;
  bool robot_failed_ = false;
};

// The limits to enforce: the settings' own, a zero taking the backend's; a limit known to neither
// is an Error, since the engine would otherwise pass any speed through.
VelocityLimits effective_limits(const VelocityLimits& configured,
                                const std::optional<VelocityLimits>& robot);

}  // namespace bearnav::detail
