// An example voting strategy: the median horizontal displacement of all matches.
#include <algorithm>

#include <bearnav/params.hpp>
#include <bearnav/voting.hpp>

namespace {

class MedianVoting final : public bearnav::VotingStrategy {
 public:
  explicit MedianVoting(const bearnav::Params& params)
      : min_matches_(params.integer_in("min_matches", 1, 10000)) {}

  bearnav::VoteResult vote(const std::vector<bearnav::Match>& matches, const cv::Size&) override {
    bearnav::VoteResult result;
    result.inliers.assign(matches.size(), true);
    result.support = static_cast<int>(matches.size());
    result.conclusive = result.support >= min_matches_;
    if (matches.empty()) return result;
    std::vector<float> dx;
    for (const auto& m : matches) dx.push_back(m.view_point.x - m.map_point.x);
    std::nth_element(dx.begin(), dx.begin() + dx.size() / 2, dx.end());
    result.shift_px = dx[dx.size() / 2];
    result.confidence = 1.0;
    return result;
  }

 private:
  int min_matches_;
};

bearnav::Plugin* create(const nlohmann::json& params) {
  return new MedianVoting(bearnav::Params(params));
}

const bearnav::PluginDescriptor descriptor{
    bearnav::kPluginAbiVersion, "median_voting", bearnav::PluginKind::Voting, "0.1.0",
    "the median horizontal displacement of all matches",
    R"({"min_matches": 3  // fewer matches than this is inconclusive
    })",
    &create};

}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
