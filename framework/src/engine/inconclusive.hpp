#pragma once

namespace bearnav::detail {

// The original stroll_bearnav slowed down when its vision lost the path: a run of steps without a
// conclusive vote is driven by the profile alone, whose error grows with the distance driven, so
// it drives that stretch slower until a vote is conclusive again. Speed and turn rate scale
// together, so the profile's curvature, and with it the path driven, stays the same.
class InconclusiveSlowdown {
 public:
  // streak: inconclusive steps in a row before slowing down, 0: never; speed: the fraction of
  // the profile's speed driven from then on.
  InconclusiveSlowdown(int streak, double speed) : streak_(streak), speed_(speed) {}

  // Called once per step with whether vision voted and the vote was not conclusive; returns the
  // factor for the step's linear and profile angular velocity.
  double pace(bool inconclusive);

 private:
  int streak_;
  double speed_;
  int run_ = 0;
};

}  // namespace bearnav::detail
