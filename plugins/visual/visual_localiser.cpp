// Along-path localisation from the images, beyond the paper: the view is aligned with the local
// maps around the current estimate, each scored by the support of its vote (the matches that agree
// on one shift, which falls off as the taught place moves away from the robot's); the best one,
// refined by a parabola through its neighbours' scores, measures where along the path the robot
// is. The measurements drive a correction of the odometric distance that moves at a bounded rate
// per metre travelled, so the replayed profile never jumps, and that stays where it is, leaving
// progress to the odometry, whenever the views do not single out one place.
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "bearnav/localiser.hpp"
#include "bearnav/params.hpp"

namespace {

class VisualLocaliser final : public bearnav::Localiser {
 public:
  explicit VisualLocaliser(const bearnav::Params& p)
      : neighbours_(p.integer_in("neighbours", 1, 10)),
        min_support_(p.integer_in("min_support", 1, 100000)),
        min_contrast_(p.number_in("min_contrast", 0.0, 10.0)),
        max_rate_(p.number_in("max_rate", 0.0, 1.0)),
        max_offset_(p.non_negative_number("max_offset")),
        max_scale_error_(p.number_in("max_scale_error", 0.0, 0.5)),
        initial_sigma_(p.positive_number("initial_sigma")),
        measurement_sigma_(p.positive_number("measurement_sigma")),
        offset_noise_(p.non_negative_number("offset_noise")),
        rate_noise_(p.non_negative_number("rate_noise")) {
    reset();
  }

  bearnav::Localisation localise(const bearnav::LocaliserInput& in) override {
    const bearnav::Map& map = *in.map;
    double travelled = last_distance_ ? in.distance - *last_distance_ : 0.0;
    if (travelled < -0.5 * map.length()) travelled += map.length();  // a new traversal began
    travelled = std::abs(travelled);
    last_distance_ = in.distance;
    travelled_total_ += travelled;
    predict(travelled);
    bearnav::Localisation at;
    if (in.view && map.local_map_count() > 0) {
      const std::size_t centre = map.nearest_local_map(in.distance + correction_);
      const std::size_t first = centre > static_cast<std::size_t>(neighbours_) ? centre - neighbours_ : 0;
      const std::size_t last =
          std::min(map.local_map_count() - 1, centre + static_cast<std::size_t>(neighbours_));
      std::vector<double> distances, scores;
      std::vector<bearnav::AlignResult> aligned;
      for (std::size_t i = first; i <= last; ++i) {
        const auto local = in.local_map(i);
        aligned.push_back(in.aligner->align(local->features, *in.view, in.image_size));
        distances.push_back(local->distance);
        scores.push_back(aligned.back().vote.conclusive ? aligned.back().vote.support : 0.0);
      }
      at.maps_compared = static_cast<int>(aligned.size());
      const auto measured = place(distances, scores);
      if (measured) update(*measured - in.distance);
      follow(travelled);
      at.map_index = map.nearest_local_map(in.distance + correction_);
      if (at.map_index >= first && at.map_index <= last)
        at.aligned = std::move(aligned[at.map_index - first]);
    } else {
      follow(travelled);
      at.map_index = map.nearest_local_map(in.distance + correction_);
    }
    at.correction = correction_;
    return at;
  }

  void reset() override {
    correction_ = offset_ = rate_ = travelled_total_ = 0.0;
    p_oo_ = initial_sigma_ * initial_sigma_;
    p_or_ = 0.0;
    p_rr_ = max_scale_error_ * max_scale_error_;
    last_distance_.reset();
  }

 private:
  // A Kalman filter over (offset, rate): the offset of the true distance along the path from the
  // odometric one, and how fast it grows per metre, which is the odometry's scale error against
  // the teach's (wheel slip on another floor). The rate carries the correction through the
  // stretches where the views cannot tell one place from the next (long straights with far
  // landmarks), where the offset would otherwise drift by the scale error times their length.
  void predict(double travelled) {
    offset_ += rate_ * travelled;
    p_oo_ += travelled * (2.0 * p_or_ + travelled * p_rr_) + offset_noise_ * offset_noise_ * travelled;
    p_or_ += travelled * p_rr_;
    p_rr_ += rate_noise_ * rate_noise_ * travelled;
  }

  void update(double measured_offset) {
    const double innovation = measured_offset - offset_;
    const double s = p_oo_ + measurement_sigma_ * measurement_sigma_;
    if (innovation * innovation > kGate * kGate * s) return;  // an outlier: another place looks alike
    const double k_o = p_oo_ / s, k_r = p_or_ / s;
    offset_ += k_o * innovation;
    rate_ = std::clamp(rate_ + k_r * innovation, -max_scale_error_, max_scale_error_);
    const double p_oo = p_oo_, p_or = p_or_;
    p_oo_ -= k_o * p_oo;
    p_or_ -= k_o * p_or;
    p_rr_ -= k_r * p_or;
    // The odometry is trusted to within its scale error: the offset never grows beyond that.
    const double bound = max_offset_ + max_scale_error_ * travelled_total_;
    offset_ = std::clamp(offset_, -bound, bound);
  }

  // The correction the repeat uses follows the filter's offset at a bounded rate per metre, so a
  // filter update never makes the replayed profile jump.
  void follow(double travelled) {
    const double step = max_rate_ * travelled;
    correction_ += std::clamp(offset_ - correction_, -step, step);
  }

  // The distance along the path the scores point to, or nothing when no local map stands out:
  // the best must have min_support votes and beat the mean of the others by min_contrast.
  std::optional<double> place(const std::vector<double>& distances,
                              const std::vector<double>& scores) const {
    if (scores.size() < 2) return std::nullopt;
    const std::size_t best = std::max_element(scores.begin(), scores.end()) - scores.begin();
    double others = 0.0;
    for (std::size_t i = 0; i < scores.size(); ++i)
      if (i != best) others += scores[i];
    others /= static_cast<double>(scores.size() - 1);
    if (scores[best] < min_support_ || scores[best] < (1.0 + min_contrast_) * others)
      return std::nullopt;
    if (best == 0 || best + 1 == scores.size()) return distances[best];
    // The vertex of the parabola through the best score and its two neighbours.
    const double left = scores[best - 1], centre = scores[best], right = scores[best + 1];
    const double curvature = left - 2.0 * centre + right;
    if (!(curvature < 0.0)) return distances[best];
    const double offset = std::clamp(0.5 * (left - right) / curvature, -0.5, 0.5);
    const double spacing =
        offset > 0 ? distances[best + 1] - distances[best] : distances[best] - distances[best - 1];
    return distances[best] + offset * spacing;
  }

  int neighbours_;
  int min_support_;
  double min_contrast_;
  double max_rate_;
  double max_offset_;
  double travelled_total_ = 0.0;
  double max_scale_error_;
  double initial_sigma_;
  double measurement_sigma_;
  double offset_noise_;
  double rate_noise_;
  static constexpr double kGate = 3.0;  // standard deviations an accepted measurement may be off
  double correction_ = 0.0;
  double offset_ = 0.0, rate_ = 0.0;
  double p_oo_ = 0.0, p_or_ = 0.0, p_rr_ = 0.0;
  std::optional<double> last_distance_;
};

bearnav::Plugin* create(const nlohmann::json& params) {
  return new VisualLocaliser(bearnav::Params(params));
}

const bearnav::PluginDescriptor descriptor{
    bearnav::kPluginAbiVersion,
    "visual",
    bearnav::PluginKind::Localiser,
    "1.0.0",
    "aligns the view with the neighbouring local maps and corrects the odometric distance toward "
    "the best supported one, smoothly and within bounds",
    R"({
      "neighbours": 2,        // local maps compared on each side of the current estimate
      "min_support": 10,      // votes the best local map needs to count as a measurement
      "min_contrast": 0.1,    // ... and by how much it must beat the mean of the others (0.1: 10 %)
      "max_rate": 0.2,        // largest change of the correction per metre travelled
      "max_offset": 1.5,      // m; the correction never exceeds this plus max_scale_error times
                              // the distance travelled, either way
      "max_scale_error": 0.1, // largest odometry scale error against the teach's, and its
                              // prior standard deviation
      "initial_sigma": 0.5,   // m, prior standard deviation of the offset at the start
      "measurement_sigma": 0.1,  // m, standard deviation of one measured place
      "offset_noise": 0.02,   // m per sqrt(m) travelled: random drift of the offset
      "rate_noise": 0.002     // 1/sqrt(m): random drift of the scale error
    })",
    &create};

}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
