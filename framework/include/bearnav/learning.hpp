#pragma once
// Maps that learn: the repeat's side of learned.bin (LearningSettings in engine.hpp).
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "bearnav/engine.hpp"
#include "bearnav/export.hpp"
#include "bearnav/learned_map.hpp"

namespace bearnav {

// Adds to the local maps a repeat visits the features its views saw that the vote did not explain
// and that no learned feature stands at already, rates and retires them (LearningSettings), and
// commits each changed local map to the map folder when the robot leaves it. Disabled, it writes
// nothing. The repeat asks it for every local map, so a traversal sees what the earlier ones
// learned.
//
// Learned features are a second experience of the place, consulted only where the taught one
// cannot settle the vote: taught() hands out the taught features, which the localiser and the
// first vote of each step use, with_learned() all of them for a second vote where the first was
// inconclusive. Mixed into every vote, features learned from the robot's own (offset) views of
// earlier traversals pull it onto those traversals instead of the taught path. Taught features
// are never retired: the experience that anchors the path is not worn away by a dark scene or
// another viewpoint. A learned feature is rated by the visits whose vote compared it, and one that
// keeps failing leaves.
//
// What a traversal learns is handed out from the next one on (next_traversal()), not at once: the
// localiser compares the view with the local maps behind the robot too, and one just learned from
// the robot's own views would look like where it is now and pull its estimate back. A local map
// learned from in this traversal is not learned from again before the next.
//
// A commit fsyncs, which takes tens of milliseconds against a control period of 100 ms, so the
// records are committed in order, each atomically, by a thread of the learner's own. A commit that
// fails stops all later ones and is thrown by the next rethrow_write_failure() or finish().
class BEARNAV_API MapLearner {
 public:
  // Stores one record durably (appended and committed) before the next is given.
  using Commit = std::function<void(const LearnedLocalMap&)>;
  // Unset `commit`: a LearnedMapWriter on the map's folder, opened here (so a map another repeat
  // is learning into is refused before the robot moves).
  MapLearner(const Map& map, const LearningSettings& settings, const RunHooks& hooks,
             Commit commit = {});
  // Waits for the commits already queued; whatever happened, what was committed stays loadable.
  ~MapLearner();
  MapLearner(const MapLearner&) = delete;
  MapLearner& operator=(const MapLearner&) = delete;

  bool enabled() const { return settings_.enabled; }
  // The taught features of the local map (of a map loaded without learned records: the map's own).
  std::shared_ptr<const LocalMap> taught(std::size_t index);
  // All its features, or null where it holds no learned ones.
  std::shared_ptr<const LocalMap> with_learned(std::size_t index);
  // One step's alignment of `view` against taught(step.map_index), or against
  // with_learned(step.map_index) where `against_learned`; `step` gives the distance and the
  // odometry heading the tracked heading error is carried forward with.
  void observe(const TelemetryRecord& step, const Features& view, const AlignResult& aligned,
               bool against_learned);
  // From now on taught() and with_learned() hand out what was learned so far.
  void next_traversal();
  // Throws the Error of a commit that failed since the learner began, naming the file.
  void rethrow_write_failure() const;
  // Learns from the visit in progress, waits for every commit, throws a failed one as
  // rethrow_write_failure() does, and reports what was learned through on_status.
  void finish();

  struct Stats {
    std::size_t updates = 0;   // learned records written
    std::size_t added = 0;    // features added
    std::size_t retired = 0;  // features that kept failing, taken out
    std::size_t commits = 0;
    double commit_ms_total = 0.0;
    double commit_ms_max = 0.0;
    double observe_ms_max = 0.0;  // the longest the control step spent in observe()
  };
  Stats stats() const;

 private:
  struct Entry {
    std::shared_ptr<const LocalMap> local_map;  // with all that was learned
    // local_map as it was when this traversal began, and its taught features
    std::shared_ptr<const LocalMap> handed_out, taught;
    std::vector<float> ratings;
    std::vector<FeatureOrigin> origins;
    std::uint32_t generation = 0;
  };
  // What one pass of the robot through a local map showed.
  struct Visit {
    std::size_t index = 0;
    std::vector<char> hit;  // per feature of the entry: an inlier of a confident vote
    bool compared_learned = false;  // a confident vote was against the learned features too
    int sure_steps = 0;  // steps with min_support matches at the tracked shift
    int best_agreeing = 0;
    double best_shift = 0.0;
    Features best_view;
    std::vector<char> best_view_explained;  // per feature of best_view: matched at the shift
  };
  // The heading error as a shift in pixels, where the robot's heading was, and how far along.
  struct Track {
    double shift_px = 0.0;
    double theta = 0.0;
    double distance = 0.0;
    int since_agreed = 0;  // steps since a vote agreed with it
  };

  struct Writer;  // the commit thread and its queue

  Entry& entry(std::size_t index);
  static void hand_out(Entry& e);
  void follow(const TelemetryRecord& step, const VoteResult& vote);
  void learn(const TelemetryRecord& step, const Features& view, const AlignResult& aligned,
             bool against_learned);
  void close_visit();

  const Map& map_;
  LearningSettings settings_;
  RunHooks hooks_;
  std::unique_ptr<Writer> writer_;
  std::map<std::size_t, Entry> entries_;
  std::optional<Visit> visit_;
  std::optional<Track> track_;
  double px_per_rad_ = 0.0;
  std::size_t view_size_ = 0;  // the most features a view gave
  Stats stats_;
};

}  // namespace bearnav
