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

// Rates, retires and adds the features of the local maps a repeat visits (LearningSettings), and
// commits each changed local map to the map folder when the robot leaves it. Disabled, it hands out
// the map's own local maps and writes nothing. The repeat asks it for every local map, so a
// traversal sees what the earlier ones learned.
//
// A commit fsyncs, which takes tens of milliseconds against a control period of 100 ms, so the
// records are committed in order, each atomically, by a thread of the learner's own; the learned
// local map the repeat steers by is updated at once. A commit that fails stops all later ones and
// is thrown by the next rethrow_write_failure() or finish().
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
  std::shared_ptr<const LocalMap> local_map(std::size_t index);
  // One step's alignment of `view` against local_map(step.map_index); `step` gives the distance
  // and the odometry heading the tracked heading error is carried forward with.
  void observe(const TelemetryRecord& step, const Features& view, const AlignResult& aligned);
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
    std::shared_ptr<const LocalMap> local_map;
    std::vector<float> ratings;
    std::vector<FeatureOrigin> origins;
    std::uint32_t generation = 0;
  };
  // What one pass of the robot through a local map showed.
  struct Visit {
    std::size_t index = 0;
    std::vector<char> hit;  // per feature of the entry: an inlier of a confident vote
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
  void follow(const TelemetryRecord& step, const VoteResult& vote);
  void learn(const TelemetryRecord& step, const Features& view, const AlignResult& aligned);
  void close_visit();

  const Map& map_;
  LearningSettings settings_;
  RunHooks hooks_;
  std::unique_ptr<Writer> writer_;
  std::map<std::uint32_t, LearnedLocalMap> stored_;  // what the map held when the run began
  std::map<std::size_t, Entry> entries_;
  std::optional<Visit> visit_;
  std::optional<Track> track_;
  double px_per_rad_ = 0.0;
  std::size_t view_size_ = 0;  // the most features a view gave
  Stats stats_;
};

}  // namespace bearnav
