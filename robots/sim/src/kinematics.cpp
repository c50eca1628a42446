#include "kinematics.hpp"

#include <algorithm>
#include <cmath>

namespace bearnav::sim {
namespace {

// Integration step: fine enough that accelerating arcs are exact to well under a millimetre.
constexpr double kMaxSubstep = 0.01;

void move_along_arc(Pose2D& pose, double distance, double turn) {
  pose.x += distance * std::cos(pose.theta + turn / 2);
  pose.y += distance * std::sin(pose.theta + turn / 2);
  pose.theta += turn;
}

}  // namespace

DiffDrive::DiffDrive(const Pose2D& start, const ActuationLimits& limits,
                     const MotionErrors& errors, std::uint64_t noise_seed)
    : limits_(limits), errors_(errors), rng_(noise_seed), true_pose_(start) {}

void DiffDrive::command(const Velocity& velocity) {
  target_.linear = std::clamp(velocity.linear, -limits_.max_linear, limits_.max_linear);
  target_.angular = std::clamp(velocity.angular, -limits_.max_angular, limits_.max_angular);
}

void DiffDrive::ramp_velocity(double dt) {
  // Both velocities move along the straight line to the command and arrive together, as a motor
  // controller ramping its set-point does, so a turn started from rest keeps its curvature.
  const double linear_change = target_.linear - velocity_.linear;
  const double angular_change = target_.angular - velocity_.angular;
  const double time_needed = std::max(std::abs(linear_change) / limits_.max_linear_accel,
                                      std::abs(angular_change) / limits_.max_angular_accel);
  const double fraction = time_needed <= dt ? 1.0 : dt / time_needed;
  velocity_.linear += fraction * linear_change;
  velocity_.angular += fraction * angular_change;
}

void DiffDrive::advance(double dt) {
  const int substeps = std::max(1, static_cast<int>(std::ceil(dt / kMaxSubstep)));
  const double h = dt / substeps;
  for (int i = 0; i < substeps; ++i) {
    const Velocity before = velocity_;
    ramp_velocity(h);
    const double wheel_distance = 0.5 * (before.linear + velocity_.linear) * h;
    const double wheel_turn = 0.5 * (before.angular + velocity_.angular) * h;
    const double spread = std::sqrt(std::abs(wheel_distance));

    const double kept = 1.0 - errors_.slip;
    const double true_distance =
        wheel_distance * kept + rng_.gaussian(1.0) * errors_.slip_noise * spread;
    const double true_turn = wheel_turn * kept + rng_.gaussian(1.0) * errors_.slip_noise * spread;
    move_along_arc(true_pose_, true_distance, true_turn);

    const double odometry_distance = wheel_distance * (1.0 + errors_.scale_error) +
                                     rng_.gaussian(1.0) * errors_.distance_noise * spread;
    const double odometry_turn = wheel_turn + rng_.gaussian(1.0) * errors_.heading_noise * spread;
    move_along_arc(odometry_.pose, odometry_distance, odometry_turn);
    odometry_.distance += std::abs(odometry_distance);
    odometry_.stamp += h;
  }
}

}  // namespace bearnav::sim
