#include "bearnav/learning.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <sstream>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include "../map/map_records.hpp"

namespace bearnav {
namespace {

std::unordered_map<std::uint64_t, std::size_t> index_by_position(const Features& features) {
  std::unordered_map<std::uint64_t, std::size_t> index;
  index.reserve(features.keypoints.size());
  for (std::size_t i = 0; i < features.keypoints.size(); ++i)
    index.emplace(position_key(features.keypoints[i].pt), i);
  return index;
}

// px: a learned feature this close to a candidate's place makes it a twin.
constexpr float kTwinPx = 2.f;

double milliseconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

struct MapLearner::Writer {
  Writer(Commit commit, std::filesystem::path file)
      : commit(std::move(commit)), file(std::move(file)), thread([this] { run(); }) {}
  ~Writer() { close(); }

  // Waits while the queue is full: a disk that far behind holds the step up rather than the
  // queue growing without bound.
  void push(LearnedLocalMap record) {
    std::unique_lock<std::mutex> lock(mutex);
    room.wait(lock, [&] { return queue.size() < kQueued || failure; });
    if (failure) return;  // nothing may land after a record that did not; the failure is thrown
    queue.push_back(std::move(record));
    wake.notify_one();
  }

  // Commits what is queued, then ends the thread.
  void close() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      closing = true;
    }
    wake.notify_one();
    if (thread.joinable()) thread.join();
  }

  void run() {
    std::unique_lock<std::mutex> lock(mutex);
    while (true) {
      wake.wait(lock, [&] { return closing || !queue.empty(); });
      if (queue.empty()) return;
      const LearnedLocalMap record = std::move(queue.front());
      queue.pop_front();
      room.notify_one();
      lock.unlock();
      const auto start = std::chrono::steady_clock::now();
      std::string failed;
      try {
        commit(record);
      } catch (const Error& e) {
        failed = e.what();  // names its file
      } catch (const std::exception& e) {
        failed = file.string() + ": " + e.what();
      } catch (...) {
        failed = file.string() + ": an unknown error";
      }
      const double ms = milliseconds_since(start);
      lock.lock();
      if (!failed.empty()) {
        failure = failed + "; learning stopped, local map " + std::to_string(record.index) +
                  " and the updates after it were not committed";
        queue.clear();
        room.notify_all();
        return;
      }
      ++commits;
      commit_ms_total += ms;
      commit_ms_max = std::max(commit_ms_max, ms);
    }
  }

  static constexpr std::size_t kQueued = 4;
  const Commit commit;
  const std::filesystem::path file;
  std::mutex mutex;
  std::condition_variable wake, room;
  std::deque<LearnedLocalMap> queue;
  bool closing = false;
  std::optional<std::string> failure;
  std::size_t commits = 0;
  double commit_ms_total = 0.0;
  double commit_ms_max = 0.0;
  std::thread thread;  // last: it starts once everything it uses is built
};

MapLearner::MapLearner(const Map& map, const LearningSettings& settings, const RunHooks& hooks,
                       Commit commit)
    : map_(map), settings_(settings), hooks_(hooks) {
  if (!settings_.enabled) return;
  const CameraInfo& camera = map.manifest().camera;
  px_per_rad_ = camera.horizontal_fov_rad > 0.0 ? camera.width / camera.horizontal_fov_rad : 0.0;
  if (!commit) {
    auto writer = std::make_shared<LearnedMapWriter>(map.directory(), settings_.write);
    commit = [writer](const LearnedLocalMap& record) {
      writer->append(record);
      writer->commit();
    };
  }
  writer_ = std::make_unique<Writer>(std::move(commit), map.directory() / detail::kLearnedFile);
}

MapLearner::~MapLearner() = default;

void MapLearner::rethrow_write_failure() const {
  if (!writer_) return;
  std::lock_guard<std::mutex> lock(writer_->mutex);
  if (writer_->failure) throw Error(*writer_->failure);
}

MapLearner::Stats MapLearner::stats() const {
  Stats stats = stats_;
  if (!writer_) return stats;
  std::lock_guard<std::mutex> lock(writer_->mutex);
  stats.updates = stats.commits = writer_->commits;
  stats.commit_ms_total = writer_->commit_ms_total;
  stats.commit_ms_max = writer_->commit_ms_max;
  return stats;
}

MapLearner::Entry& MapLearner::entry(std::size_t index) {
  auto found = entries_.find(index);
  if (found != entries_.end()) return found->second;
  Entry& e = entries_[index];
  e.local_map = map_.local_map(index);
  const std::size_t count = e.local_map->features.keypoints.size();
  if (const LearnedState* stored = map_.learned(index); stored && stored->ratings.size() == count) {
    e.ratings = stored->ratings;
    e.origins = stored->origins;
    e.generation = stored->generation;
  } else {
    e.ratings.assign(count, 0.f);
    e.origins.assign(count, FeatureOrigin::Taught);
  }
  hand_out(e);
  return e;
}

void MapLearner::hand_out(Entry& e) {
  if (e.handed_out == e.local_map) return;
  e.handed_out = e.taught = e.local_map;
  std::vector<int> taught_rows;
  for (std::size_t k = 0; k < e.origins.size(); ++k)
    if (e.origins[k] == FeatureOrigin::Taught) taught_rows.push_back(int(k));
  if (taught_rows.size() == e.origins.size()) return;
  auto part = std::make_shared<LocalMap>(*e.local_map);
  const Features& all = e.local_map->features;
  part->features.keypoints.clear();
  part->features.descriptors.create(int(taught_rows.size()), all.descriptors.cols,
                                    all.descriptors.type());
  for (std::size_t i = 0; i < taught_rows.size(); ++i) {
    part->features.keypoints.push_back(all.keypoints[std::size_t(taught_rows[i])]);
    all.descriptors.row(taught_rows[i]).copyTo(part->features.descriptors.row(int(i)));
  }
  e.taught = std::move(part);
}

// Without learning, a local map that learned nothing is handed out as the map holds it, so an
// opened map's cache alone decides what stays in memory.
std::shared_ptr<const LocalMap> MapLearner::taught(std::size_t index) {
  if (!settings_.enabled && !map_.learned(index)) return map_.local_map(index);
  return entry(index).taught;
}

std::shared_ptr<const LocalMap> MapLearner::with_learned(std::size_t index) {
  if (!settings_.enabled && !map_.learned(index)) return nullptr;
  const Entry& e = entry(index);
  return e.taught == e.handed_out ? nullptr : e.handed_out;
}

void MapLearner::next_traversal() {
  if (!settings_.enabled) return;
  close_visit();
  for (auto& [index, e] : entries_) hand_out(e);
}

// A scene shifted right (positive shift) means the robot turned left of the taught heading, so
// the shift grows with the robot's own turn and shrinks with the turn the taught path makes.
void MapLearner::follow(const TelemetryRecord& step, const VoteResult& vote) {
  if (track_) {
    double travelled = step.distance - track_->distance;
    if (travelled < 0.0) travelled += map_.length();  // the next traversal began
    const ProfileEntry& taught = map_.profile_at(track_->distance);
    const double taught_turn = taught.linear > 0.0 ? travelled * taught.angular / taught.linear : 0.0;
    const double turn = std::remainder(step.odometry.theta - track_->theta, 2.0 * CV_PI);
    track_->shift_px += (turn - taught_turn) * px_per_rad_;
    track_->theta = step.odometry.theta;
    track_->distance = step.distance;
    if (vote.conclusive && std::abs(vote.shift_px - track_->shift_px) <= settings_.agree_px) {
      track_->shift_px = 0.5 * (track_->shift_px + vote.shift_px);
      track_->since_agreed = 0;
    } else if (++track_->since_agreed > settings_.lost_steps) {
      track_.reset();
    }
  }
  const bool sure = vote.conclusive && vote.support >= settings_.min_support &&
                    vote.confidence >= settings_.min_confidence;
  if (!track_ && sure) track_ = Track{vote.shift_px, step.odometry.theta, step.distance, 0};
}

void MapLearner::observe(const TelemetryRecord& step, const Features& view,
                         const AlignResult& aligned, bool against_learned) {
  if (!settings_.enabled) return;
  const auto start = std::chrono::steady_clock::now();
  learn(step, view, aligned, against_learned);
  stats_.observe_ms_max = std::max(stats_.observe_ms_max, milliseconds_since(start));
}

void MapLearner::learn(const TelemetryRecord& step, const Features& view,
                       const AlignResult& aligned, bool against_learned) {
  const std::size_t index = step.map_index;
  if (visit_ && visit_->index != index) close_visit();
  Entry& e = entry(index);
  follow(step, aligned.vote);
  if (e.handed_out != e.local_map) return;  // `aligned` is against what this traversal began with
  if (!visit_) {
    Visit visit;  // not emplace(): clang 14 deems a nested struct with member initialisers
                  // not default-constructible inside its enclosing class
    visit.index = index;
    visit.hit.assign(e.ratings.size(), 0);
    visit_ = std::move(visit);
  }
  view_size_ = std::max(view_size_, view.keypoints.size());
  if (!track_) return;
  const double shift = track_->shift_px;
  std::vector<std::size_t> agreeing;
  for (std::size_t m = 0; m < aligned.matches.size(); ++m) {
    const cv::Point2f d = aligned.matches[m].view_point - aligned.matches[m].map_point;
    if (std::abs(d.x - shift) <= settings_.agree_px && std::abs(d.y) <= 2.0 * settings_.agree_px)
      agreeing.push_back(m);
  }
  if (agreeing.size() < std::size_t(settings_.min_support)) return;
  ++visit_->sure_steps;
  visit_->compared_learned |= against_learned;
  const auto map_index = index_by_position(e.local_map->features);
  for (const std::size_t m : agreeing)
    if (const auto found = map_index.find(position_key(aligned.matches[m].map_point));
        found != map_index.end())
      visit_->hit[found->second] = 1;
  if (int(agreeing.size()) <= visit_->best_agreeing) return;
  visit_->best_agreeing = int(agreeing.size());
  visit_->best_shift = shift;
  visit_->best_view.info = view.info;
  visit_->best_view.keypoints = view.keypoints;
  visit_->best_view.descriptors = view.descriptors.clone();
  visit_->best_view_explained.assign(view.keypoints.size(), 0);
  const auto view_index = index_by_position(view);
  for (const std::size_t m : agreeing)
    if (const auto found = view_index.find(position_key(aligned.matches[m].view_point));
        found != view_index.end())
      visit_->best_view_explained[found->second] = 1;
}

void MapLearner::close_visit() {
  if (!visit_) return;
  const Visit visit = std::move(*visit_);
  visit_.reset();
  if (visit.sure_steps == 0) return;  // nothing here is sure enough to learn from
  Entry& e = entry(visit.index);
  const Features& old = e.local_map->features;
  const float top = float(settings_.max_rating);
  std::vector<std::size_t> kept;
  for (std::size_t k = 0; k < e.ratings.size(); ++k) {
    if (e.origins[k] == FeatureOrigin::Taught) {
      kept.push_back(k);
      continue;
    }
    if (visit.compared_learned)
      e.ratings[k] = std::clamp(e.ratings[k] + (visit.hit[k] ? 1.f : -1.f), -top, top);
    if (e.ratings[k] > float(settings_.retire_below)) kept.push_back(k);
  }

  // What the best view saw that the local map did not explain, moved to where the local map
  // would have it (the tracked shift taken off), strongest first, while there is room. A vote that
  // left the learned features out explains none of the view's features by them, so a place where
  // a feature was learned already is not learned again: twins would count twice in every vote.
  const auto cell = [](float x, float y) {
    return (std::uint64_t(std::uint32_t(std::lround(x / kTwinPx))) << 32) |
           std::uint32_t(std::lround(y / kTwinPx));
  };
  std::unordered_set<std::uint64_t> learned_cells;
  for (const std::size_t k : kept)
    if (e.origins[k] == FeatureOrigin::Learned)
      learned_cells.insert(cell(old.keypoints[k].pt.x, old.keypoints[k].pt.y));
  const auto near_learned = [&](float x, float y) {
    for (const float dx : {-kTwinPx, 0.f, kTwinPx})
      for (const float dy : {-kTwinPx, 0.f, kTwinPx})
        if (learned_cells.count(cell(x + dx, y + dy))) return true;
    return false;
  };
  const int width = map_.manifest().camera.width;
  std::vector<std::size_t> candidates;
  for (std::size_t j = 0; j < visit.best_view.keypoints.size(); ++j) {
    const float x = visit.best_view.keypoints[j].pt.x - float(visit.best_shift);
    const float y = visit.best_view.keypoints[j].pt.y;
    if (!visit.best_view_explained[j] && x >= 0.f && (width <= 0 || x < float(width)) &&
        !near_learned(x, y))
      candidates.push_back(j);
  }
  std::sort(candidates.begin(), candidates.end(), [&](std::size_t a, std::size_t b) {
    return visit.best_view.keypoints[a].response > visit.best_view.keypoints[b].response;
  });
  const std::size_t capacity = std::size_t(settings_.capacity * double(view_size_));
  const std::size_t room = capacity > kept.size() ? capacity - kept.size() : 0;
  const std::size_t added = std::min({candidates.size(), room,
                                      std::size_t(settings_.max_added * double(view_size_))});

  // A visit that compared no learned feature rated none, and the taught ones are not rated: with
  // nothing added the local map is as it was.
  if (added == 0 && !visit.compared_learned) return;
  const std::size_t count = kept.size() + added;
  LearnedLocalMap record;
  record.index = std::uint32_t(visit.index);
  record.generation = ++e.generation;
  record.features.info = old.info;
  record.features.keypoints.reserve(count);
  record.features.descriptors.create(int(count), old.info.length, old.info.type);
  record.ratings.reserve(count);
  record.origins.reserve(count);
  const auto push = [&](const cv::KeyPoint& keypoint, const cv::Mat& row, float rating,
                        FeatureOrigin origin) {
    row.copyTo(record.features.descriptors.row(int(record.features.keypoints.size())));
    record.features.keypoints.push_back(keypoint);
    record.ratings.push_back(rating);
    record.origins.push_back(origin);
  };
  for (const std::size_t k : kept)
    push(old.keypoints[k], old.descriptors.row(int(k)), e.ratings[k], e.origins[k]);
  for (std::size_t c = 0; c < added; ++c) {
    cv::KeyPoint keypoint = visit.best_view.keypoints[candidates[c]];
    keypoint.pt.x -= float(visit.best_shift);
    push(keypoint, visit.best_view.descriptors.row(int(candidates[c])), 0.f,
         FeatureOrigin::Learned);
  }
  stats_.added += added;
  stats_.retired += e.ratings.size() - kept.size();

  auto local_map = std::make_shared<LocalMap>(*e.local_map);
  local_map->features = record.features;
  e.local_map = std::move(local_map);
  e.ratings = record.ratings;
  e.origins = record.origins;
  writer_->push(std::move(record));
}

void MapLearner::finish() {
  if (!settings_.enabled) return;
  close_visit();
  writer_->close();
  rethrow_write_failure();
  if (!hooks_.on_status) return;
  const Stats s = stats();
  std::ostringstream line;
  line.setf(std::ios::fixed);
  line.precision(2);
  line << "learning: " << s.updates << " local map updates committed to "
       << map_.directory().string() << " (" << s.added << " features added, " << s.retired
       << " that kept failing retired); commit "
       << (s.commits ? s.commit_ms_total / double(s.commits) : 0.0) << " ms mean, "
       << s.commit_ms_max << " ms max, in the background; the control step spent at most "
       << s.observe_ms_max << " ms learning";
  hooks_.on_status(line.str());
}

}  // namespace bearnav
