// Along-path localisation from the images, beyond the paper: the view is aligned with the local
// maps around the current estimate, each scored by the support of its vote (the matches that agree
// on one shift, which falls off as the taught place moves away from the robot's). The one that
// stands out, or else the one nearest the estimate, says near which local map the robot is; where
// exactly comes from parallax: between two taught local maps a feature's bearing changes by an
// amount that depends on its bearing and depth (outward on both sides as the camera advances), so
// the view's bearings against that local map's, feature by feature, are a common heading shift
// plus the along-path offset times that feature's taught change per metre. A robust line fit gives
// both, and the offset's standard error. A sideways offset moves the bearings too, and where all
// landmarks stand on one side (a curve) it reads as an along-path one; the features' heights in
// the image do not move with it, so since 1.4.0 the offset comes from them (the bearings' fit
// still gives the heading), measured from the local maps on either side of the place and averaged.
// Where parallax cannot be measured (too few features seen in neighbouring local maps), a
// parabola through the scores of the standout local map and its neighbours stands in. The
// measurements drive a correction of the odometric distance that moves at a bounded rate per
// metre travelled, so the replayed profile never jumps, and that stays where it is, leaving
// progress to the odometry, whenever the views say nothing. Since 1.5.0, with the offset along the
// path known from the heights, what remains of the bearings' shifts says how far to the side of
// the path the robot is (for the repeat to steer toward it), and a path whose end comes back to
// its start is closed where the first and last local maps place each other.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <iterator>
#include <memory>
#include <optional>
#include <tuple>
#include <utility>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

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
        rate_noise_(p.non_negative_number("rate_noise")),
        parallax_(p.boolean("parallax")),
        min_parallax_features_(p.integer_in("min_parallax_features", 3, 100000)),
        parallax_sigma_floor_(p.positive_number("parallax_sigma_floor")),
        heights_(p.one_of("parallax_from", {"heights", "bearings"}) == "heights"),
        lateral_noise_(p.non_negative_number("lateral_noise")),
        lateral_sigma_floor_(p.positive_number("lateral_sigma_floor")),
        close_loops_(p.boolean("close_loops")) {
    reset();
  }

  bearnav::Localisation localise(const bearnav::LocaliserInput& in) override {
    const bearnav::Map& map = *in.map;
    double travelled = last_distance_ ? in.distance - *last_distance_ : 0.0;
    // A new traversal began.
    if (travelled < -0.5 * map.length()) travelled += loop_length_.value_or(map.repeat_length());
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
      std::vector<std::shared_ptr<const bearnav::LocalMap>> locals;
      std::vector<bearnav::AlignResult> aligned;
      for (std::size_t i = first; i <= last; ++i) {
        locals.push_back(in.local_map(i));
        aligned.push_back(in.aligner->align(locals.back()->features, *in.view, in.image_size));
        distances.push_back(locals.back()->distance);
        scores.push_back(aligned.back().vote.conclusive ? aligned.back().vote.support : 0.0);
      }
      at.maps_compared = static_cast<int>(aligned.size());
      // Parallax needs no local map to stand out by its votes, only a view sharing features with
      // one: on straights with far landmarks neighbouring local maps get the same support.
      const double estimate = in.distance + offset_;
      const auto best = distinct_best(scores);
      const std::size_t base =
          best ? *best : std::clamp(map.nearest_local_map(estimate), first, last) - first;
      std::optional<Measurement> measured;
      if (parallax_ && aligned[base].vote.conclusive) {
        measured = place_by_parallax(base, locals, aligned[base], in);
        if (measured && measured->by_heights && !measured->beyond)
          measured = from_either_side(*measured, base, distances, locals, aligned, in);
      }
      if (!measured && best)
        measured = Measurement{parabola_vertex(distances, scores, *best), measurement_sigma_};
      if (measured && update(measured->distance - in.distance, measured->sigma) &&
          measured->lateral)
        at.lateral = follow_sideways(*measured->lateral,
                                     std::max(measured->lateral_sigma, lateral_sigma_floor_));
      follow(travelled);
      at.map_index = map.nearest_local_map(in.distance + correction_);
      if (at.map_index >= first && at.map_index <= last)
        at.aligned = std::move(aligned[at.map_index - first]);
    } else {
      follow(travelled);
      at.map_index = map.nearest_local_map(in.distance + correction_);
    }
    at.correction = correction_;
    at.replay_pace = replay_pace_;
    return at;
  }

  // A path closes where the robot is back at its first local map's place: its last local map
  // then sees the first's scene from a little past it (the operator stopped late), and the first
  // sees the last's from a little behind. Each place comes by parallax from the two local maps
  // on either side of it, and each of the four fits says where the path meets its start; their
  // mean counts if it lies within kMaxParallaxSpan before the operator's end.
  std::optional<double> closes_at(const bearnav::LocaliserInput& in) override {
    loop_length_.reset();
    const bearnav::Map& map = *in.map;
    const std::size_t count = map.local_map_count();
    if (!close_loops_ || !parallax_ || !heights_ || count < 2 * kClosingMaps) return std::nullopt;
    std::vector<std::shared_ptr<const bearnav::LocalMap>> start, end;
    for (std::size_t i = 0; i < kClosingMaps; ++i) {
      start.push_back(in.local_map(i));
      end.push_back(in.local_map(count - kClosingMaps + i));
    }
    // Two places whose views look alike are not one unless the odometry, for all its drift, also
    // brought the robot back near its start and its heading: a path that turned away can end
    // facing a scene like its first.
    const bearnav::Pose2D& began = start.front()->odometry_pose;
    const bearnav::Pose2D& ended = end.back()->odometry_pose;
    const double turned = std::remainder(ended.theta - began.theta, 2.0 * CV_PI);
    if (std::abs(turned) > kMaxClosingTurn ||
        std::hypot(ended.x - began.x, ended.y - began.y) > kMaxClosingDrift * map.length())
      return std::nullopt;
    const auto place = [&](const std::vector<std::shared_ptr<const bearnav::LocalMap>>& locals,
                           std::size_t base,
                           const bearnav::LocalMap& seen) -> std::optional<double> {
      const bearnav::AlignResult aligned =
          in.aligner->align(locals[base]->features, seen.features, in.image_size);
      if (!aligned.vote.conclusive) return std::nullopt;
      const auto fit = place_by_parallax(base, locals, aligned, in);
      if (!fit || !fit->by_heights || fit->beyond) return std::nullopt;
      return fit->distance;
    };
    double sum = 0.0;
    int fits = 0;
    for (const std::size_t base : {std::size_t{0}, std::size_t{1}})
      if (const auto at = place(start, base, *end.back()))
        sum += end.back()->distance - (*at - start.front()->distance), ++fits;
    for (const std::size_t base : {kClosingMaps - 2, kClosingMaps - 1})
      if (const auto at = place(end, base, *start.front())) sum += *at, ++fits;
    if (fits == 0) return std::nullopt;
    const double closes = sum / fits;
    const double stopped = map.repeat_length();
    if (!(closes <= stopped && closes >= stopped - kMaxParallaxSpan)) return std::nullopt;
    loop_length_ = closes;
    return closes;
  }

  void reset() override {
    correction_ = offset_ = rate_ = travelled_total_ = 0.0;
    replay_pace_ = 1.0;
    p_oo_ = initial_sigma_ * initial_sigma_;
    p_or_ = 0.0;
    p_rr_ = max_scale_error_ * max_scale_error_;
    lateral_ = 0.0;
    p_lateral_ = kUnknownLateral * kUnknownLateral;
    last_distance_.reset();
    loop_length_.reset();
    motions_.clear();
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
    p_lateral_ += lateral_noise_ * lateral_noise_ * travelled;
  }

  // An innovation within kGate standard deviations of what the filter expects (variance `s`).
  static bool within_gate(double innovation, double s) {
    return innovation * innovation <= kGate * kGate * s;
  }

  // False for an outlier: another place looks alike.
  bool update(double measured_offset, double sigma) {
    const double innovation = measured_offset - offset_;
    const double s = p_oo_ + sigma * sigma;
    if (!within_gate(innovation, s)) return false;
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
    return true;
  }

  // The sideways offset, filtered over the views: it moves by the robot's heading error times the
  // distance, which the filter takes as a random walk. Nothing for an outlier.
  std::optional<double> follow_sideways(double measured, double sigma) {
    const double innovation = measured - lateral_;
    const double s = p_lateral_ + sigma * sigma;
    if (!within_gate(innovation, s)) return std::nullopt;
    const double gain = p_lateral_ / s;
    lateral_ += gain * innovation;
    p_lateral_ -= gain * p_lateral_;
    return lateral_;
  }

  // The correction the repeat uses follows the filter's offset at a bounded rate per metre, so a
  // filter update never makes the replayed profile jump. While it takes up a gap wider than one
  // accepted measurement can open once the filter has settled, 3 measurement errors (a start
  // behind the taught one, found by a run of them), the repeat replays the profile at another
  // pace than the robot covers the path, which grows by 1 + rate_ per odometric metre. A
  // narrower gap may be a wrong measurement's, and turning by the profile's pace there steers by
  // it: on the oval at night, with learning, a gap of one measurement's error (0.1 m) already
  // raised the worst loop end from 0.162 to 0.269 m.
  void follow(double travelled) {
    const double step = max_rate_ * travelled;
    const double gap = offset_ - correction_;
    const double moved = std::clamp(gap, -step, step);
    correction_ += moved;
    if (travelled > 0.0)
      replay_pace_ = std::abs(gap) > kGate * measurement_sigma_
                         ? (1.0 + moved / travelled) / (1.0 + rate_)
                         : 1.0;
  }

  struct Measurement {
    double distance;  // along the path, m
    double sigma;     // its standard deviation, m
    bool by_heights = false;  // from the features' heights (else from their bearings)
    bool beyond = false;      // a fit by the heights beyond kMaxParallaxSpan from its local map
    std::optional<double> lateral;  // m left of the taught path, where the heights measured
    double lateral_sigma = 0.0;     // its standard error, m
  };

  // The local map whose vote stands out, or nothing: the best must have min_support votes and
  // beat the mean of the others by min_contrast.
  std::optional<std::size_t> distinct_best(const std::vector<double>& scores) const {
    if (scores.size() < 2) return std::nullopt;
    const std::size_t best = std::max_element(scores.begin(), scores.end()) - scores.begin();
    double others = 0.0;
    for (std::size_t i = 0; i < scores.size(); ++i)
      if (i != best) others += scores[i];
    others /= static_cast<double>(scores.size() - 1);
    if (scores[best] < min_support_ || scores[best] < (1.0 + min_contrast_) * others)
      return std::nullopt;
    return best;
  }

  // The vertex of the parabola through the best score and its two neighbours.
  static double parabola_vertex(const std::vector<double>& distances,
                                const std::vector<double>& scores, std::size_t best) {
    if (best == 0 || best + 1 == scores.size()) return distances[best];
    const double left = scores[best - 1], centre = scores[best], right = scores[best + 1];
    const double curvature = left - 2.0 * centre + right;
    if (!(curvature < 0.0)) return distances[best];
    const double offset = std::clamp(0.5 * (left - right) / curvature, -0.5, 0.5);
    const double spacing =
        offset > 0 ? distances[best + 1] - distances[best] : distances[best] - distances[best - 1];
    return distances[best] + offset * spacing;
  }

  // Where each feature of local map `from` is in local map `to` (image position), for the
  // features the two share: the taught motion of the features between two places. Kept for the
  // few pairs around the robot (shared, so that one dropped from the cache outlives the step
  // using it); a learning repeat that replaces a local map's features makes a new pair.
  using FeaturePositions = std::unordered_map<std::uint64_t, cv::Point2f>;
  std::shared_ptr<const FeaturePositions> taught_motion(
      const std::shared_ptr<const bearnav::LocalMap>& from,
      const std::shared_ptr<const bearnav::LocalMap>& to, const bearnav::LocaliserInput& in) {
    for (const PairMotion& pair : motions_)
      if (pair.from == from && pair.to == to) return pair.positions_in_to;
    if (motions_.size() >= kPairsKept) motions_.pop_front();
    auto positions_in_to = std::make_shared<FeaturePositions>();
    const bearnav::AlignResult shared = in.aligner->align(from->features, to->features, in.image_size);
    for (const bearnav::Match& m : shared.matches)
      if (std::abs(m.view_point.y - m.map_point.y) <= kMaxVerticalMotionPx)
        positions_in_to->emplace(bearnav::position_key(m.map_point), m.view_point);
    motions_.push_back({from, to, positions_in_to});
    return positions_in_to;
  }

  // A local map next to the one a parallax fit measures from, and the features' taught motion
  // from that one to it.
  struct Neighbour {
    std::shared_ptr<const FeaturePositions> positions;
    double along;    // m from the measuring local map
    double heading;  // the taught turn from the measuring local map, as a bearing shift (rad)
  };

  // A feature the view shares with the measuring local map whose taught motion toward a
  // neighbour is known.
  struct SharedFeature {
    const bearnav::Match* match;
    double taught_bearing;  // rad, left positive
    double bearing_rate;    // its taught change per metre (rad/m)
    double bearing_shift;   // the view's bearing less the taught one (rad)
    std::optional<double> height_rate;  // px/m, once the heights' fit has looked for it
  };

  // The taught change per metre of a quantity of the feature at `taught_point` in the measuring
  // local map (`at_base` there; `value` of its position in a neighbour, if any): between the
  // neighbours on either side, or between the one it is seen in and the measuring local map.
  // Nothing where no neighbour sees it.
  template <typename Value>
  static std::optional<double> taught_rate(const cv::Point2f& taught_point,
                                           const std::vector<Neighbour>& neighbours, double at_base,
                                           const Value& value) {
    double lo_along = 0.0, lo = at_base, hi_along = 0.0, hi = at_base;
    const std::uint64_t key = bearnav::position_key(taught_point);
    for (const Neighbour& n : neighbours)
      if (const auto found = n.positions->find(key); found != n.positions->end())
        if (const std::optional<double> there = value(found->second, n)) {
          if (n.along < 0) lo_along = n.along, lo = *there;
          else hi_along = n.along, hi = *there;
        }
    if (hi_along - lo_along <= 0.0) return std::nullopt;
    return (hi - lo) / (hi_along - lo_along);
  }

  // The view's place from parallax against local map `best` of the compared ones and its
  // neighbours (see the top of the file), in bearings (rad, left positive), in which a turn of
  // the robot moves every feature alike. Each feature the view shares with `best` whose taught
  // bearing change per metre q towards a neighbour is known gives a point (q, view bearing -
  // taught bearing) on the line heading + offset * q; the taught turn between the two places adds
  // the same to every q and goes into the heading.
  std::optional<Measurement> place_by_parallax(
      std::size_t best, const std::vector<std::shared_ptr<const bearnav::LocalMap>>& locals,
      const bearnav::AlignResult& view, const bearnav::LocaliserInput& in) {
    const double focal =
        0.5 * in.image_size.width / std::tan(0.5 * in.map->manifest().camera.horizontal_fov_rad);
    const double centre_x = 0.5 * in.image_size.width;
    const auto bearing = [&](double x) { return std::atan((centre_x - x) / focal); };
    const double here = locals[best]->distance;
    std::vector<Neighbour> neighbours;
    for (const std::size_t j : {best - 1, best + 1})
      if (j < locals.size()) {  // best - 1 wraps around for best = 0
        const double there = locals[j]->distance;
        const double turn = there > here ? in.map->turn_between(here, there)
                                         : -in.map->turn_between(there, here);
        neighbours.push_back({taught_motion(locals[best], locals[j], in), there - here, -turn});
      }
    // On a sharp corner a local map's view turns by up to 1.3 rad from its neighbours', where a
    // few centimetres along the path are a large turn, and the heights, whose turn is removed
    // with the bearings' heading, did worse than the bearings: the square at night, 2 loop ends
    // in 30 above the profile alone's.
    bool by_heights = heights_;
    for (const Neighbour& n : neighbours)
      by_heights = by_heights && std::abs(n.heading) <= kMaxHeightsTurn;
    // For the heights, the line's heading term must be the view's heading: less the taught turn,
    // which on a sharp corner is radians per metre.
    const auto bearing_there = [&](const cv::Point2f& p, const Neighbour& n) {
      return std::optional<double>(bearing(p.x) - (by_heights ? n.heading : 0.0));
    };
    std::vector<SharedFeature> shared;
    for (const bearnav::Match& m : view.matches) {
      const double taught = bearing(m.map_point.x);
      if (const auto q = taught_rate(m.map_point, neighbours, taught, bearing_there))
        shared.push_back({&m, taught, *q, bearing(m.view_point.x) - taught});
    }
    if (static_cast<int>(shared.size()) < min_parallax_features_) return std::nullopt;
    std::vector<cv::Vec2d> rows;
    std::vector<double> y;
    for (const SharedFeature& f : shared) {
      rows.emplace_back(1.0, f.bearing_rate);
      y.push_back(f.bearing_shift);
    }
    const auto line = robust_line(rows, y, focal);
    if (!line) return std::nullopt;
    auto [fit, sigma_offset] = *line;
    std::optional<std::pair<double, double>> sideways;
    if (by_heights) {
      const auto vertical = place_by_heights(shared, neighbours, fit[0], focal, in);
      if (!vertical) return std::nullopt;
      std::tie(fit, sigma_offset) = *vertical;
      sideways = sideways_by_parallax(shared, fit[1], focal, in.image_size);
    }
    if (sigma_offset > measurement_sigma_) return std::nullopt;
    const double sigma = std::max(sigma_offset, parallax_sigma_floor_);
    if (std::abs(fit[1]) <= kMaxParallaxSpan) {
      Measurement measured{here + fit[1], sigma, by_heights};
      if (sideways) std::tie(measured.lateral, measured.lateral_sigma) = *sideways;
      return measured;
    }
    // Beyond its span a fit is no place, but past the path's first or last local map no local
    // map brackets the view either, and the scores' parabola would place it within them, where
    // the filter then settles. There a fit by the heights (which a sideways offset leaves alone)
    // still says about how far: a start 0.9 m behind the first measured 0.4-0.8 m. It counts, the
    // less the further beyond.
    const std::size_t index = in.map->nearest_local_map(here);
    const bool outward = fit[1] < 0 ? index == 0 : index + 1 == in.map->local_map_count();
    if (!by_heights || !outward) return std::nullopt;
    const double beyond = std::abs(fit[1]) - kMaxParallaxSpan;
    return Measurement{here + fit[1], std::max(sigma, beyond), true, true};
  }

  // A fit measures the place from its base local map with each feature's taught change per
  // metre, which is noisy, and that flattens the fit toward the base: on the oval by day, views
  // 0.1 m behind their base measured 0.07 m behind it, 0.1 m ahead 0.09 m. Measured from the local
  // maps on either side of the place `first` found, and averaged, the two pulls cancel.
  Measurement from_either_side(
      const Measurement& first, std::size_t base, const std::vector<double>& distances,
      const std::vector<std::shared_ptr<const bearnav::LocalMap>>& locals,
      const std::vector<bearnav::AlignResult>& aligned, const bearnav::LocaliserInput& in) {
    // Beyond the compared local maps (a start behind the path's) there are not two sides.
    if (!(first.distance >= distances.front() && first.distance < distances.back())) return first;
    std::size_t behind = 0;
    while (distances[behind + 1] <= first.distance) ++behind;
    const std::size_t ahead = behind + 1;
    double sum = 0.0, sigma = 0.0, lateral_sum = 0.0, lateral_sigma = 0.0;
    int count = 0, lateral_count = 0;
    for (const std::size_t k : {behind, ahead}) {
      if (!aligned[k].vote.conclusive) continue;
      const auto fit = k == base ? first : place_by_parallax(k, locals, aligned[k], in);
      if (!fit || !fit->by_heights || fit->beyond) continue;
      sum += fit->distance, sigma = std::max(sigma, fit->sigma), ++count;
      if (fit->lateral)
        lateral_sum += *fit->lateral, lateral_sigma = std::max(lateral_sigma, fit->lateral_sigma),
            ++lateral_count;
    }
    if (count == 0) return first;
    Measurement averaged{sum / count, sigma, true};
    if (lateral_count > 0) averaged.lateral = lateral_sum / lateral_count;
    averaged.lateral_sigma = lateral_sigma;
    return averaged;
  }

  // Along-path offset from the features' heights in the image, which advancing scales away from
  // the horizon by depth / (depth - offset) and a sideways step leaves alone: the view's height
  // of each feature against the base local map's, both turned back to the base's heading (a turn
  // changes a feature's depth), is an intercept (pitch) plus the offset times the feature's
  // taught change of height per metre.
  std::optional<std::pair<cv::Vec2d, double>> place_by_heights(
      std::vector<SharedFeature>& shared, const std::vector<Neighbour>& neighbours,
      double heading, double focal, const bearnav::LocaliserInput& in) const {
    const double centre_x = 0.5 * in.image_size.width, centre_y = 0.5 * in.image_size.height;
    std::vector<cv::Vec2d> rows;
    std::vector<double> y;
    // A feature's height above the centre as a camera at the same place turned by `shift` (the
    // bearings' shift it makes) back to the base's heading would see it: its depth scales by
    // cos(bearing) / cos(bearing - shift). Nothing where the turn takes it out of sight.
    const auto height = [&](const cv::Point2f& p, double shift) -> std::optional<double> {
      const double bearing = std::atan((centre_x - (p.x + 0.5)) / focal);
      const double turned = std::cos(bearing - shift);
      if (!(turned > kMinTurnedCosine)) return std::nullopt;
      return (centre_y - (p.y + 0.5)) * std::cos(bearing) / turned;
    };
    for (SharedFeature& f : shared) {
      const bearnav::Match& m = *f.match;
      const double taught = centre_y - (m.map_point.y + 0.5);
      const auto seen = height(m.view_point, heading);
      if (!seen) continue;
      const auto change_there = [&](const cv::Point2f& p,
                                    const Neighbour& n) -> std::optional<double> {
        const auto there = height(p, n.heading);
        if (!there) return std::nullopt;
        return *there - taught;
      };
      f.height_rate = taught_rate(m.map_point, neighbours, 0.0, change_there);
      if (!f.height_rate) continue;
      rows.emplace_back(1.0, *f.height_rate);
      y.push_back(*seen - taught);
    }
    if (static_cast<int>(rows.size()) < min_parallax_features_) return std::nullopt;
    return robust_line(rows, y, 1.0);
  }

  // The view's offset to the side of the taught path (m, left positive), once the heights gave
  // the offset along it, and its standard error: what the offset along leaves of each feature's
  // bearing shift is the heading plus the sideways offset times -cos^2(bearing) / depth. The
  // feature's taught change of height gives its depth: advancing a metre moves a feature away
  // from the horizon by its height over its depth. (Its bearing's change says so too, less the
  // taught turn; with it the sideways offsets followed the sim's truth less closely, correlation
  // 0.38-0.49 against 0.66-0.74 over the oval's loops by day.)
  std::optional<std::pair<double, double>> sideways_by_parallax(
      const std::vector<SharedFeature>& shared, double along, double focal,
      const cv::Size& image_size) const {
    const double centre_y = 0.5 * image_size.height;
    std::vector<cv::Vec2d> rows;
    std::vector<double> y;
    for (const SharedFeature& f : shared) {
      const double up = centre_y - (f.match->map_point.y + 0.5);
      if (!f.height_rate || std::abs(up) < kMinHeightPx) continue;
      const double inverse_depth = *f.height_rate / up;
      if (!(inverse_depth > 0.0)) continue;
      const double cos_b = std::cos(f.taught_bearing);
      rows.emplace_back(1.0, -cos_b * cos_b * inverse_depth);
      y.push_back(f.bearing_shift - along * f.bearing_rate);
    }
    if (static_cast<int>(rows.size()) < min_parallax_features_) return std::nullopt;
    const auto line = robust_line(rows, y, focal);
    if (!line || !(std::abs(line->first[1]) < kMaxParallaxSpan)) return std::nullopt;
    return std::make_pair(line->first[1], line->second);
  }

  // The densest line (below), then least-squares fits that each keep what lies near the last
  // line, so that wrong matches and moved objects drop out, down to the features' localisation
  // noise; `pixels_per_unit` is the pixels in a unit of y. The fit and its offset's standard
  // error.
  std::optional<std::pair<cv::Vec2d, double>> robust_line(const std::vector<cv::Vec2d>& rows,
                                                          const std::vector<double>& y,
                                                          double pixels_per_unit) const {
    cv::Vec2d fit = densest_line(rows, y, kSearchBandPx / pixels_per_unit);
    double sigma_offset = 0.0;
    for (const double band_px : kInlierBandsPx) {
      const auto inlier = [&](std::size_t k) {
        return std::abs(y[k] - rows[k].dot(fit)) <= band_px / pixels_per_unit;
      };
      cv::Matx22d normal = cv::Matx22d::zeros();
      cv::Vec2d moment(0.0, 0.0);
      int n = 0;
      for (std::size_t k = 0; k < rows.size(); ++k)
        if (inlier(k)) normal += rows[k] * rows[k].t(), moment += rows[k] * y[k], ++n;
      if (n < min_parallax_features_) return std::nullopt;
      bool invertible = false;
      const cv::Matx22d inverse = normal.inv(cv::DECOMP_LU, &invertible);
      if (!invertible) return std::nullopt;
      const cv::Vec2d next = inverse * moment;
      double residuals = 0.0;
      for (std::size_t k = 0; k < rows.size(); ++k)
        if (inlier(k)) {
          const double r = y[k] - rows[k].dot(next);
          residuals += r * r;
        }
      sigma_offset = std::sqrt(residuals / std::max(1, n - 2) * inverse(1, 1));
      fit = next;
    }
    return std::make_pair(fit, sigma_offset);
  }

  // The line heading + offset * q (rows (1, q), values y) that the most rows lie near, over the
  // offsets a fit may measure: each offset's residuals are counted in bins of `band`, and the
  // fullest pair of neighbouring bins holds the heading. A least-squares start over the vote's
  // inliers (a window of tens of pixels) was flattened by their wrong matches, and bands
  // narrowing around a flat line keep only the features that agree with it: on the oval's
  // curves, in a traced loop, the fits then measured the base local map itself (0.00-0.02 m from
  // it) wherever the robot was between two.
  static cv::Vec2d densest_line(const std::vector<cv::Vec2d>& rows, const std::vector<double>& y,
                                double band) {
    cv::Vec2d best(0.0, 0.0);
    int best_count = 0;
    std::vector<double> residuals(rows.size());
    std::vector<int> counts;
    for (int step = -kSearchSteps; step <= kSearchSteps; ++step) {
      const double offset = kMaxParallaxSpan * step / kSearchSteps;
      for (std::size_t k = 0; k < rows.size(); ++k) residuals[k] = y[k] - offset * rows[k][1];
      const auto [lowest, highest] = std::minmax_element(residuals.begin(), residuals.end());
      const double origin = *lowest;
      counts.assign(static_cast<std::size_t>((*highest - origin) / band) + 2, 0);
      for (const double r : residuals) ++counts[static_cast<std::size_t>((r - origin) / band)];
      for (std::size_t b = 0; b + 1 < counts.size(); ++b) {
        const int count = counts[b] + counts[b + 1];
        // A tie goes to the offset nearer the base: features that all share one q (far
        // landmarks) fit every offset alike.
        if (count > best_count || (count == best_count && std::abs(offset) < std::abs(best[1]))) {
          best_count = count;
          best = cv::Vec2d(origin + (b + 1) * band, offset);
        }
      }
    }
    return best;
  }

  struct PairMotion {
    std::shared_ptr<const bearnav::LocalMap> from, to;
    std::shared_ptr<const FeaturePositions> positions_in_to;
  };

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
  bool parallax_;
  int min_parallax_features_;
  double parallax_sigma_floor_;
  bool heights_;
  double lateral_noise_;
  double lateral_sigma_floor_;
  bool close_loops_;
  std::deque<PairMotion> motions_;
  static constexpr std::size_t kPairsKept = 12;  // the pairs of the compared window, and a few
  // Features of adjacent local maps move vertically by a few pixels at most (outward from the
  // horizon as the camera advances); more is a wrong match.
  static constexpr float kMaxVerticalMotionPx = 4.f;
  // The fit measures within a local map's spacing or so of the best one; further is a poor fit.
  static constexpr double kMaxParallaxSpan = 0.3;
  // The search for the densest line tries offsets in steps of kMaxParallaxSpan / kSearchSteps
  // (1 cm) with bins of kSearchBandPx; the least-squares fits then narrow their bands down to the
  // features' localisation noise.
  static constexpr int kSearchSteps = 30;
  static constexpr double kSearchBandPx = 2.0;
  static constexpr double kInlierBandsPx[] = {3.0, 2.0, 1.5};
  // A feature that a turn would put within 12 degrees of the side says too little of its depth.
  static constexpr double kMinTurnedCosine = 0.2;
  // The largest taught turn between a local map and a neighbour (rad) at which the heights place
  // the view: the oval's curves turn 0.17 rad between two, the square's corners up to 1.3.
  static constexpr double kMaxHeightsTurn = 0.5;
  // A feature nearer the horizon than this (px) moves too little in height to give its depth.
  static constexpr double kMinHeightPx = 20.0;
  static constexpr double kGate = 3.0;  // standard deviations an accepted measurement may be off
  double correction_ = 0.0;
  double replay_pace_ = 1.0;
  double offset_ = 0.0, rate_ = 0.0;
  double p_oo_ = 0.0, p_or_ = 0.0, p_rr_ = 0.0;
  // Before the first measurement the sideways offset is anything a repeat may start from.
  static constexpr double kUnknownLateral = 1.0;
  double lateral_ = 0.0, p_lateral_ = 0.0;
  std::optional<double> last_distance_;
  std::optional<double> loop_length_;  // where the path closes, as closes_at() found
  // The local maps at either end of the path that closes_at() compares.
  static constexpr std::size_t kClosingMaps = 3;
  // How far a closed path's odometry may have drifted from its start by the end: turned, in
  // radians, and moved, as a fraction of the path's length.
  static constexpr double kMaxClosingTurn = 0.5;
  static constexpr double kMaxClosingDrift = 0.2;
};

bearnav::Plugin* create(const nlohmann::json& params) {
  return new VisualLocaliser(bearnav::Params(params));
}

const bearnav::PluginDescriptor descriptor{
    bearnav::kPluginAbiVersion,
    "visual",
    bearnav::PluginKind::Localiser,
    "1.5.0",
    "aligns the view with the neighbouring local maps, measures its place between them and to "
    "the side of the path by parallax, corrects the odometric distance toward it, smoothly and "
    "within bounds, and ends the loops of a closed path where it meets its start",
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
      "measurement_sigma": 0.1,  // m, standard deviation of a place measured by the scores, and
                                 // the largest accepted for one measured by parallax
      "parallax": true,       // measure the place by parallax (false: by the scores alone)
      "parallax_from": "heights",    // the along-path offset from the features' heights in the
                                     // image, which a sideways offset leaves alone ("bearings":
                                     // from their bearings, version 1.3.1's method)
      "min_parallax_features": 8,    // features a parallax fit needs
      "parallax_sigma_floor": 0.08,  // m; the standard deviation a parallax fit is given at least:
                                     // fits of successive views share their scene, so their errors
                                     // are not independent
      "offset_noise": 0.02,   // m per sqrt(m) travelled: random drift of the offset
      "rate_noise": 0.002,    // 1/sqrt(m): random drift of the scale error
      "lateral_noise": 0.05,  // m per sqrt(m) travelled: random drift of the sideways offset
      "lateral_sigma_floor": 0.02, // m; the standard deviation a sideways fit is given at least
      "close_loops": true     // where the path ends back at its start, end every loop there
                              // (false: where the operator stopped)
    })",
    &create};

}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
