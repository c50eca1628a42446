// A voting plugin with one parameter, for parameter checking and library lifetime tests.
#include "bearnav/params.hpp"
#include "bearnav/voting.hpp"

namespace {

class ConstantVoting final : public bearnav::VotingStrategy {
 public:
  explicit ConstantVoting(double shift) : shift_(shift) {}
  bearnav::VoteResult vote(const std::vector<bearnav::Match>& matches, const cv::Size&) override {
    bearnav::VoteResult result;
    result.conclusive = true;
    result.shift_px = shift_;
    result.support = static_cast<int>(matches.size());
    result.inliers.assign(matches.size(), true);
    return result;
  }

 private:
  double shift_;
};

bearnav::Plugin* create(const nlohmann::json& params) {
  return new ConstantVoting(bearnav::Params(params).number_in("shift_px", -1000, 1000));
}

const bearnav::PluginDescriptor descriptor{
    bearnav::kPluginAbiVersion, "constant_voting", bearnav::PluginKind::Voting, "1.0.0",
    "always answers shift_px", R"({
      // the answer, in pixels
      "shift_px": 5})",
    &create, R"(["shift_px"])"};

}  // namespace

BEARNAV_EXPORT_PLUGIN(descriptor)
