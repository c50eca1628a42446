// Histogram voting as in the BearNav paper: every match votes with its horizontal displacement,
// the most voted bin wins and is refined by the mean displacement of the matches in and around it.
#include <algorithm>
#include <cmath>

#include "bearnav/error.hpp"
#include "bearnav/params.hpp"
#include "bearnav/voting.hpp"

namespace {

// Finer bins than a tenth of a pixel only split the votes of one displacement; the bin count is
// bounded so that a vote never allocates more than some megabytes.
constexpr double kMinBinWidth = 0.1;  // as the message below says
constexpr int kMaxHalfBins = 1 << 20;

class HistogramVoting final : public bearnav::VotingStrategy {
 public:
  explicit HistogramVoting(const bearnav::Params& params)
      : bin_width_(params.positive_number("bin_width")),
        max_shift_px_(params.number_in("max_shift_px", 0.0, 1e5)),
        max_vertical_px_(params.non_negative_number("max_vertical_px")),
        inlier_window_bins_(params.number_in("inlier_window_bins", 0.5, 20.0)),
        min_support_(params.integer_in("min_support", 1, 100000)),
        min_fraction_(params.number_in("min_fraction", 0.0, 1.0)),
        max_runner_up_ratio_(params.number_in("max_runner_up_ratio", 0.0, 1.0)) {
    if (bin_width_ < kMinBinWidth)
      throw bearnav::ParamError("/bin_width",
                                "expected a number >= 0.1, got " + params.raw("bin_width").dump());
  }

  bearnav::VoteResult vote(const std::vector<bearnav::Match>& matches,
                           const cv::Size& image_size) override {
    bearnav::VoteResult result;
    result.inliers.assign(matches.size(), false);
    const double max_shift = max_shift_px_ > 0 ? max_shift_px_ : image_size.width;
    // Bins are centred on multiples of the bin width, so a displacement of -3 px and one of +3 px
    // share the centre bin. floor() (not truncation toward zero) keeps negative bins as wide as
    // positive ones, the defect of the original code.
    const double half_bins_wanted = std::ceil(max_shift / bin_width_);
    if (half_bins_wanted > kMaxHalfBins)
      throw bearnav::Error("histogram voting: bin_width " + std::to_string(bin_width_) +
                           " px over shifts up to " + std::to_string(max_shift) + " px makes " +
                           std::to_string(2 * half_bins_wanted + 1) + " bins; at most " +
                           std::to_string(2 * kMaxHalfBins + 1) +
                           " are allowed (raise bin_width or set max_shift_px)");
    const int half_bins = static_cast<int>(half_bins_wanted);
    const int bins = 2 * half_bins + 1;
    result.curve_step_px = bin_width_;
    result.curve_origin_px = -(half_bins + 0.5) * bin_width_;
    result.scores.assign(bins, 0.0);

    std::vector<int> bin_of(matches.size(), -1);
    int considered = 0;
    for (size_t i = 0; i < matches.size(); ++i) {
      const cv::Point2f d = matches[i].view_point - matches[i].map_point;
      if (std::abs(d.y) > max_vertical_px_ || std::abs(d.x) > max_shift) continue;
      const int bin = static_cast<int>(std::floor((d.x - result.curve_origin_px) / bin_width_));
      if (bin < 0 || bin >= bins) continue;
      bin_of[i] = bin;
      result.scores[bin] += 1.0;
      ++considered;
    }
    if (considered == 0) return result;

    int winner = 0;
    for (int b = 1; b < bins; ++b)
      if (better(result.scores, b, winner, half_bins)) winner = b;

    const double centre = result.curve_origin_px + (winner + 0.5) * bin_width_;
    const double window = inlier_window_bins_ * bin_width_;
    double sum = 0.0;
    for (size_t i = 0; i < matches.size(); ++i) {
      if (bin_of[i] < 0) continue;
      const double dx = matches[i].view_point.x - matches[i].map_point.x;
      if (std::abs(dx - centre) > window) continue;
      result.inliers[i] = true;
      sum += dx;
      ++result.support;
    }
    result.considered = considered;
    result.confidence = static_cast<double>(result.support) / considered;
    result.runner_up_support = runner_up(result.scores, winner);
    // A ratio of 1 is the paper's vote: the fullest bin wins even where another window of bins
    // holds more votes than the winner's inlier window.
    result.conclusive = result.support >= min_support_ && result.confidence >= min_fraction_ &&
                        (max_runner_up_ratio_ >= 1.0 ||
                         result.runner_up_support <= max_runner_up_ratio_ * result.support);
    if (result.support > 0) result.shift_px = sum / result.support;
    return result;
  }

  double max_vertical_displacement() const override { return max_vertical_px_; }

 private:
  // The fuller bin wins; a tie goes to the bin with fuller neighbours, then to the smaller shift,
  // so the result never depends on the order of the matches.
  static bool better(const std::vector<double>& scores, int a, int b, int centre_bin) {
    if (scores[a] != scores[b]) return scores[a] > scores[b];
    auto around = [&](int i) {
      return scores[i] + (i > 0 ? scores[i - 1] : 0.0) +
             (i + 1 < static_cast<int>(scores.size()) ? scores[i + 1] : 0.0);
    };
    if (around(a) != around(b)) return around(a) > around(b);
    return std::abs(a - centre_bin) < std::abs(b - centre_bin);
  }

  // The strongest peak whose votes the winner's do not share: window sums (the whole bins within
  // the inlier window) around every bin whose window leaves at least one bin free beside the
  // winner's. A runner-up right beside the window would count the winner's own spread.
  int runner_up(const std::vector<double>& scores, int winner) const {
    const int reach = static_cast<int>(std::floor(inlier_window_bins_ - 0.5));
    const int bins = static_cast<int>(scores.size());
    std::vector<double> prefix(bins + 1, 0.0);
    for (int b = 0; b < bins; ++b) prefix[b + 1] = prefix[b] + scores[b];
    double best = 0.0;
    for (int b = 0; b < bins; ++b) {
      if (std::abs(b - winner) <= 2 * reach + 1) continue;
      const double sum = prefix[std::min(bins, b + reach + 1)] - prefix[std::max(0, b - reach)];
      best = std::max(best, sum);
    }
    return static_cast<int>(best);
  }

  double bin_width_;
  double max_shift_px_;
  double max_vertical_px_;
  double inlier_window_bins_;
  int min_support_;
  double min_fraction_;
  double max_runner_up_ratio_;
};

bearnav::Plugin* create(const nlohmann::json& params) {
  return new HistogramVoting(bearnav::Params(params));
}

// Defaults of the original system (20 px bins, inliers within 1.5 bins of the winner, 3 inliers to
// steer) with its later 100 px vertical limit: camera tilt differs between sessions, and 50 px
// rejected true matches on the shared seasonal sets. The runner-up gate (README, "Confident
// votes"): on michigan, 0.5 is the loosest ratio whose kept estimates were wrong at most 1% of the
// time (planetarium, held out: 0.2%, keeping 48%); the support fraction separated right from
// wrong less well there and adds nothing, so it is off (the paper's method: 0 and 1).
const bearnav::PluginDescriptor descriptor{
    bearnav::kPluginAbiVersion,
    "histogram",
    bearnav::PluginKind::Voting,
    "1.1.0",
    "histogram of horizontal displacements; the fullest bin, refined by the mean of its inliers",
    R"({
      "bin_width": 20,            // px per histogram bin
      "max_shift_px": 0,          // largest |shift| considered, px; 0 = the image width
      "max_vertical_px": 100,     // matches displaced more than this vertically do not vote (with
                                  // matching's prune_vertical, nor are they candidates)
      "inlier_window_bins": 1.5,  // matches this many bins around the winner are inliers
      "min_support": 3,           // fewer inliers than this is inconclusive
      "min_fraction": 0.0,        // nor is a winner with less than this share of the votes
      "max_runner_up_ratio": 0.5  // nor one whose runner-up has more than this times its support
                                  // (1: no runner-up gate)
    })",
    &create};

}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
