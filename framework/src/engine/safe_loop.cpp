#include "safe_loop.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace bearnav::detail {
namespace {

using Clock = std::chrono::steady_clock;

bool finite(const Velocity& v) { return std::isfinite(v.linear) && std::isfinite(v.angular); }

std::string seconds_text(double seconds) {
  std::ostringstream out;
  out.precision(3);
  out << std::fixed << seconds << " s";
  return out.str();
}

}  // namespace

VelocityLimits effective_limits(const VelocityLimits& configured,
                                const std::optional<VelocityLimits>& robot) {
  const auto pick = [&](double mine, double VelocityLimits::*field, const char* name) {
    if (mine > 0.0) return mine;
    if (robot && (*robot).*field > 0.0) return (*robot).*field;
    throw Error(std::string("/repeat/") + name +
                ": 0 takes the robot's limit, but the robot backend states none; set a limit");
  };
  return {pick(configured.max_linear, &VelocityLimits::max_linear, "max_linear"),
          pick(configured.max_angular, &VelocityLimits::max_angular, "max_angular"),
          pick(configured.max_linear_accel, &VelocityLimits::max_linear_accel, "max_linear_accel"),
          pick(configured.max_angular_accel, &VelocityLimits::max_angular_accel,
               "max_angular_accel")};
}

RobotGuard::RobotGuard(RobotBackend& robot, const SafetySettings& safety, double period)
    : robot_(robot),
      limits_(effective_limits(safety.limits, robot.velocity_limits())),
      period_(period),
      max_overrun_periods_(safety.max_overrun_periods),
      last_refresh_(Clock::now()) {
  if (!robot_.simulated()) {
    keeper_running_ = true;
    keeper_ = std::thread([this] { keep_commanding(); });
  }
}

RobotGuard::~RobotGuard() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    keeper_running_ = false;
  }
  wake_.notify_all();
  if (keeper_.joinable()) keeper_.join();
  // Nothing may escape a destructor that runs while an exception unwinds; a backend that cannot
  // send zero now has its own destructor (which stops the robot) as the last line.
  try {
    std::lock_guard<std::mutex> lock(mutex_);
    send_locked({});
  } catch (...) {
  }
}

void RobotGuard::send_locked(const Velocity& velocity) {
  last_sent_ = velocity;
  robot_.command_velocity(velocity);
}

Velocity RobotGuard::command(const Velocity& wanted) {
  if (!finite(wanted))
    throw Error("refusing a non-finite velocity command (" + std::to_string(wanted.linear) +
                " m/s, " + std::to_string(wanted.angular) + " rad/s); stopping the robot");
  std::lock_guard<std::mutex> lock(mutex_);
  Velocity target{std::clamp(wanted.linear, -limits_.max_linear, limits_.max_linear),
                  std::clamp(wanted.angular, -limits_.max_angular, limits_.max_angular)};
  // Both components ramp by one common fraction, so the path's curvature is kept while the speed
  // changes, as a differential drive's own ramp does.
  const double linear_change = target.linear - last_sent_.linear;
  const double angular_change = target.angular - last_sent_.angular;
  const double needed = std::max(std::abs(linear_change) / limits_.max_linear_accel,
                                 std::abs(angular_change) / limits_.max_angular_accel);
  if (needed > period_) {
    const double fraction = period_ / needed;
    target = {last_sent_.linear + linear_change * fraction,
              last_sent_.angular + angular_change * fraction};
  }
  last_refresh_ = Clock::now();
  send_locked(target);
  return target;
}

void RobotGuard::stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  last_refresh_ = Clock::now();
  send_locked({});
}

void RobotGuard::keep_commanding() {
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(period_));
  std::unique_lock<std::mutex> lock(mutex_);
  while (keeper_running_) {
    wake_.wait_for(lock, period);
    if (!keeper_running_) break;
    const bool loop_alive = Clock::now() - last_refresh_ <= period * max_overrun_periods_;
    try {
      send_locked(loop_alive ? last_sent_ : Velocity{});
    } catch (...) {
      // The loop's own next command reports a broken transport; the keeper only keeps it alive.
    }
  }
}

ControlClock::ControlClock(RobotGuard& robot, double period)
    : robot_(robot),
      simulated_(robot.unguarded().simulated()),
      period_(period),
      start_(robot.locked([](RobotBackend& r) { return r.now(); })),
      last_advance_(start_),
      next_(Clock::now()),
      step_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period))) {}

void ControlClock::step() {
  if (simulated_) {
    robot_.locked([&](RobotBackend& r) { r.advance(period_); });
    return;
  }
  next_ += step_;
  const auto now = Clock::now();
  if (now > next_) {
    overruns_ += static_cast<int>((now - next_) / step_) + 1;
    next_ = now;
  } else {
    std::this_thread::sleep_until(next_);
  }
  robot_.locked([&](RobotBackend& r) {
    const double time = r.now();
    r.advance(std::max(time - last_advance_, 1e-6));
    last_advance_ = time;
  });
}

double ControlClock::elapsed() const {
  return robot_.locked([](RobotBackend& r) { return r.now(); }) - start_;
}

void wait_for_sensors(RobotGuard& robot, ControlClock& clock, const SafetySettings& safety,
                      bool need_camera, const RunHooks& hooks) {
  bool announced = false;
  while (true) {
    // Plain variables, not a structured binding: C++17 lambdas cannot capture those.
    bool odometry = false, camera = false;
    robot.locked([&](RobotBackend& r) {
      odometry = r.odometry().has_value();
      camera = !need_camera || !r.camera_frame().image.empty();
    });
    if (odometry && camera) return;
    std::vector<std::string> missing;
    robot.locked([&](RobotBackend& r) {
      if (!odometry) missing.push_back(r.describe_input("odometry"));
      if (!camera) missing.push_back(r.describe_input("camera"));
    });
    if (clock.elapsed() >= safety.startup_timeout)
      throw Error("nothing received from " + join(missing, " nor ") + " within " +
                  seconds_text(safety.startup_timeout) +
                  " (/safety/startup_timeout); check the topic names, QoS and that the robot "
                  "driver runs");
    if (!announced && hooks.on_status) hooks.on_status("waiting for " + join(missing, " and "));
    announced = true;
    if (hooks.stop && hooks.stop->load())
      throw Error("interrupted while waiting for " + join(missing, " and "));
    robot.stop();
    clock.step();
  }
}

Odometry fresh_odometry(RobotGuard& robot, const SafetySettings& safety, double* age) {
  return robot.locked([&](RobotBackend& r) {
    const std::optional<Odometry> odometry = r.odometry();
    const double now = r.now();
    *age = odometry ? now - odometry->stamp : HUGE_VAL;
    if (!odometry || *age > safety.sensor_timeout)
      throw Error(r.describe_input("odometry") + " went silent: the newest odometry is " +
                  (odometry ? seconds_text(*age) : std::string("missing")) +
                  " old, beyond /safety/sensor_timeout " + seconds_text(safety.sensor_timeout) +
                  "; stopped the robot");
    return *odometry;
  });
}

CameraFrame current_frame(RobotGuard& robot, const SafetySettings& safety, double* age,
                          bool* fresh) {
  return robot.locked([&](RobotBackend& r) {
    CameraFrame frame = r.camera_frame();
    *age = frame.image.empty() ? HUGE_VAL : r.now() - frame.stamp;
    *fresh = *age <= safety.camera_timeout;
    if (*age > safety.camera_stop_timeout)
      throw Error(r.describe_input("camera") + " went silent: the newest frame is " +
                  (frame.image.empty() ? std::string("missing") : seconds_text(*age)) +
                  " old, beyond /safety/camera_stop_timeout " +
                  seconds_text(safety.camera_stop_timeout) + "; stopped the robot");
    return frame;
  });
}

ObserverFanout::ObserverFanout(RobotBackend& robot, const RunHooks& hooks, bool teaching)
    : hooks_(hooks), robot_observer_(robot.observer()), teaching_(teaching) {}

void ObserverFanout::step(const StepSnapshot& snapshot) {
  const auto call = [&](bool& failed, const char* who, auto&& work) {
    if (failed) return;
    try {
      work();
    } catch (const std::exception& e) {
      failed = true;
      if (hooks_.on_status) hooks_.on_status(std::string(who) + " failed and is off: " + e.what());
    } catch (...) {
      failed = true;
      if (hooks_.on_status) hooks_.on_status(std::string(who) + " failed and is off");
    }
  };
  if (hooks_.on_step) call(hooks_failed_, "step observer", [&] { hooks_.on_step(snapshot); });
  if (robot_observer_)
    call(robot_failed_, "robot debug output", [&] { robot_observer_->on_step(snapshot); });
}

void ObserverFanout::stopped(TelemetryRecord last) {
  std::string message = "stopped by an unknown error";
  try {
    throw;
  } catch (const std::exception& e) {
    message = std::string("stopped: ") + e.what();
  } catch (...) {
  }
  last.command = {};
  last.correction = 0.0;
  StepSnapshot snapshot;
  snapshot.record = &last;
  snapshot.teaching = teaching_;
  step(snapshot);
  end(message);
}

void ObserverFanout::end(const std::string& message) {
  if (!robot_observer_ || robot_failed_) return;
  try {
    robot_observer_->on_end(message);
  } catch (...) {
  }
}

}  // namespace bearnav::detail
