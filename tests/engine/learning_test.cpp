#include <gtest/gtest.h>

#include <future>
#include <map>
#include <stdexcept>

#include "bearnav/engine.hpp"
#include "bearnav/evaluation.hpp"
#include "bearnav/file_io.hpp"
#include "bearnav/learned_map.hpp"
#include "bearnav/learning.hpp"
#include "random_features.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;


// Two local maps of 40 features on a straight path.
Map write_map(const fs::path& dir) {
  MapManifest manifest;
  manifest.frontend = "test";
  manifest.descriptor_info = {cv::NORM_HAMMING, CV_8U, 32};
  manifest.camera = {320, 240, 0.78};
  MapWriter writer(dir, manifest, {/*fsync=*/false});
  writer.add_profile_entry({0.0, 0.2, 0.0});
  for (int i = 0; i < 2; ++i) {
    LocalMap local_map;
    local_map.distance = 1.0 * i;
    local_map.features = test::random_features(40, 7 + i, 40, 240);
    writer.add_local_map(local_map);
  }
  writer.finish(2.0);
  return Map::load(dir);
}

LearningSettings learning() {
  LearningSettings settings;
  settings.enabled = true;
  settings.min_support = 5;
  settings.min_confidence = 0.5;
  settings.write.fsync = false;
  return settings;
}

// A view of local map 0 from a robot turned so that the scene moved 10 px right: its first 28
// features are seen again, 12 new ones are seen instead of the other 12, and 4 of those are
// matched wrongly to taught features (at another shift). `confidence` is what the vote reports;
// `fresh_seed` places the new ones.
struct Sight {
  Features view;
  AlignResult aligned;
};
Sight sight_of(const LocalMap& taught, double confidence, std::uint64_t fresh_seed = 99) {
  constexpr float kShift = 10.f;
  Sight s;
  const Features fresh = test::random_features(12, fresh_seed, 40, 240);
  s.view.info = taught.features.info;
  s.view.descriptors.create(40, 32, CV_8U);
  for (int i = 0; i < 40; ++i) {
    const bool seen = i < 28;
    cv::KeyPoint keypoint = seen ? taught.features.keypoints[i] : fresh.keypoints[i - 28];
    if (seen) keypoint.pt.x += kShift;
    s.view.keypoints.push_back(keypoint);
    (seen ? taught.features.descriptors.row(i) : fresh.descriptors.row(i - 28))
        .copyTo(s.view.descriptors.row(i));
  }
  for (int i = 0; i < 28; ++i)
    s.aligned.matches.push_back({taught.features.keypoints[i].pt, s.view.keypoints[i].pt, 3.f});
  for (int i = 0; i < 4; ++i)
    s.aligned.matches.push_back(
        {taught.features.keypoints[30 + i].pt, s.view.keypoints[28 + i].pt + cv::Point2f(0, 0), 90.f});
  VoteResult& vote = s.aligned.vote;
  vote.conclusive = true;
  vote.shift_px = kShift;
  vote.support = 28;
  vote.confidence = confidence;
  vote.inliers.assign(32, false);
  for (int i = 0; i < 28; ++i) vote.inliers[i] = true;
  return s;
}

TelemetryRecord step_at(std::size_t index, double distance) {
  TelemetryRecord step;
  step.map_index = index;
  step.distance = distance;
  return step;
}

// One pass through local map 0, closed by the first step at local map 1; `against_learned` says
// the vote was against the learned features too.
void visit(MapLearner& learner, const Sight& sight, double distance, bool against_learned = false) {
  learner.observe(step_at(0, distance), sight.view, sight.aligned, against_learned);
  learner.observe(step_at(1, distance + 0.6), Features{}, AlignResult{}, false);
}

// How many of the record's features of `origin` have each rating.
std::map<float, int> ratings_of(const LearnedLocalMap& record, FeatureOrigin origin) {
  std::map<float, int> count;
  for (std::size_t i = 0; i < record.origins.size(); ++i)
    if (record.origins[i] == origin) ++count[record.ratings[i]];
  return count;
}

// Passes through local map 0, each in a traversal of its own, each seeing new features of its
// own (fresh seeds from `first_seed` on).
void visits(MapLearner& learner, const LocalMap& taught, int passes, bool against_learned,
            std::uint64_t first_seed) {
  for (int pass = 0; pass < passes; ++pass) {
    visit(learner, sight_of(taught, 0.9, first_seed + pass), 2.0 * pass, against_learned);
    learner.next_traversal();
  }
}

TEST(MapLearner, AddsWhatTheViewSawShiftedIntoTheMapAndKeepsTheTaught) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  const LocalMap taught = *map.local_map(0);
  const Sight sight = sight_of(taught, 0.9);
  MapLearner learner(map, learning(), {});
  visit(learner, sight, 0.0);
  learner.finish();

  const auto learned = read_learned(map.directory());
  ASSERT_EQ(learned.count(0), 1u);
  const LearnedLocalMap& record = learned.at(0);
  EXPECT_EQ(record.generation, 1u);
  // The 40 taught features, then at most a quarter of a view's worth of new ones.
  ASSERT_EQ(record.features.keypoints.size(), 50u);
  // The taught features are kept as they were, unrated.
  for (int i = 0; i < 40; ++i) {
    EXPECT_EQ(record.origins[i], FeatureOrigin::Taught);
    EXPECT_EQ(record.ratings[i], 0.f) << "feature " << i;
    EXPECT_EQ(record.features.keypoints[i].pt, taught.features.keypoints[i].pt);
  }
  for (int i = 40; i < 50; ++i) {
    EXPECT_EQ(record.origins[i], FeatureOrigin::Learned);
    EXPECT_EQ(record.ratings[i], 0.f);
    // Where the taught image would have it: the view's position less the shift.
    bool found = false;
    for (int j = 28; j < 40; ++j)
      found |= record.features.keypoints[i].pt == sight.view.keypoints[j].pt - cv::Point2f(10, 0);
    EXPECT_TRUE(found) << "learned feature " << i << " is not a shifted view feature";
  }
  // The strongest of the unexplained view features came first.
  EXPECT_GE(record.features.keypoints[40].response, record.features.keypoints[49].response);
  // The traversal that learned goes on with the taught local map; the next one sees what was
  // learned, for the votes the taught features leave inconclusive, and so does a later run.
  EXPECT_EQ(learner.with_learned(0), nullptr);
  learner.next_traversal();
  ASSERT_NE(learner.with_learned(0), nullptr);
  EXPECT_EQ(learner.with_learned(0)->features.keypoints.size(), 50u);
  EXPECT_EQ(learner.taught(0)->features.keypoints.size(), 40u);
  const Map reloaded = Map::load(map.directory());
  EXPECT_EQ(reloaded.local_map(0)->features.keypoints.size(), 50u);
  MapLearner later(reloaded, LearningSettings{}, {});
  EXPECT_EQ(later.taught(0)->features.keypoints.size(), 40u);
  ASSERT_NE(later.with_learned(0), nullptr);
  EXPECT_EQ(later.with_learned(0)->features.keypoints.size(), 50u);
}

// A local map learned from is not learned from again in the same traversal: the votes of that
// traversal were against the local map it began with.
TEST(MapLearner, LearnsFromALocalMapOncePerTraversal) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  const Sight sight = sight_of(*map.local_map(0), 0.9);
  MapLearner learner(map, learning(), {});
  visit(learner, sight, 0.0);
  visit(learner, sight, 2.0);
  learner.next_traversal();
  visit(learner, sight_of(*map.local_map(0), 0.9, 100), 4.0);
  learner.finish();
  EXPECT_EQ(read_learned(map.directory()).at(0).generation, 2u);
}

// Learned features that keep failing leave; taught ones stay, whatever the views show. The first
// pass learns 10 features, each later one votes against them, does not see them, and learns 10
// more.
TEST(MapLearner, LearnedFeaturesThatKeepFailingAreRetiredTaughtOnesStay) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  const LocalMap taught = *map.local_map(0);
  {
    MapLearner learner(map, learning(), {});
    visits(learner, taught, 1, false, 99);
    visits(learner, taught, 1, /*against_learned=*/true, 100);
    learner.finish();
  }
  // A later run goes on from the ratings the map holds.
  const Map reloaded = Map::load(map.directory());
  MapLearner learner(reloaded, learning(), {});
  visits(learner, taught, 2, /*against_learned=*/true, 101);
  learner.finish();
  const LearnedLocalMap record = read_learned(map.directory()).at(0);
  EXPECT_EQ(record.generation, 4u);
  EXPECT_EQ(ratings_of(record, FeatureOrigin::Taught), (std::map<float, int>{{0.f, 40}}))
      << "12 of them no view showed again, yet they stay, unrated";
  // The first pass's 10 failed three visits and are gone; the later passes' failed 2, 1 and 0.
  EXPECT_EQ(ratings_of(record, FeatureOrigin::Learned),
            (std::map<float, int>{{-2.f, 10}, {-1.f, 10}, {0.f, 10}}));
  ASSERT_NE(learner.with_learned(0), nullptr);
  const std::size_t count = learner.with_learned(0)->features.keypoints.size();
  EXPECT_EQ(count, record.features.keypoints.size());
  EXPECT_LE(count, 80u) << "more than `capacity` views' worth of features";
}

// A learned feature loses rating for a visit that voted against the learned features and did not
// see it, not for one whose vote the taught features settled.
TEST(MapLearner, LearnedFeaturesAreRatedWhereTheVoteComparedThem) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  const LocalMap taught = *map.local_map(0);
  MapLearner learner(map, learning(), {});
  visits(learner, taught, 2, false, 99);
  visits(learner, taught, 1, /*against_learned=*/true, 101);
  learner.finish();
  const LearnedLocalMap record = read_learned(map.directory()).at(0);
  ASSERT_EQ(record.generation, 3u);
  // The first two visits' features were compared once, unseen; the third visit's own not yet.
  EXPECT_EQ(ratings_of(record, FeatureOrigin::Learned),
            (std::map<float, int>{{-1.f, 20}, {0.f, 10}}));
}

// The same view again adds only what it saw and was not learned yet: a vote that left the learned
// features out explains none of the view's features by them, and learning them again would make
// twins that count twice in every vote. A visit that changes nothing commits nothing.
TEST(MapLearner, APlaceLearnedAlreadyIsNotLearnedAgain) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  const LocalMap taught = *map.local_map(0);
  MapLearner learner(map, learning(), {});
  std::vector<std::size_t> sizes;
  for (int pass = 0; pass < 3; ++pass) {
    visits(learner, taught, 1, false, 99);
    sizes.push_back(learner.with_learned(0)->features.keypoints.size());
  }
  learner.finish();
  // 10 of the 12 new features (a quarter of a view's worth), then the other 2, then none.
  EXPECT_EQ(sizes, (std::vector<std::size_t>{50, 52, 52}));
  EXPECT_EQ(read_learned(map.directory()).at(0).generation, 2u);
}

TEST(MapLearner, LearnsNothingFromVotesThatAreNotSure) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  const Sight sight = sight_of(*map.local_map(0), 0.3);  // below min_confidence
  MapLearner learner(map, learning(), {});
  visit(learner, sight, 0.0);
  learner.finish();
  EXPECT_TRUE(read_learned(map.directory()).empty());
  learner.next_traversal();
  EXPECT_EQ(learner.with_learned(0), nullptr);
}

// The control step hands what it learned to the learner's writer and goes on. The first commit is
// held here until the test has driven a second visit, which a step that waited for its commits
// could not do: the hold is bounded only so that such a learner fails this test instead of
// hanging it.
TEST(MapLearner, TheStepGoesOnWhileACommitIsHeld) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  const LocalMap taught = *map.local_map(0);
  std::promise<void> entered, release;
  std::future<void> commit_entered = entered.get_future();
  std::shared_future<void> released = release.get_future().share();
  bool held_until_released = true;
  std::vector<std::uint32_t> committed;  // written by the commit thread, read after finish()
  LearnedMapWriter writer(map.directory(), {/*fsync=*/false});
  MapLearner learner(map, learning(), {}, [&](const LearnedLocalMap& record) {
    if (committed.empty()) {
      entered.set_value();
      held_until_released = released.wait_for(std::chrono::seconds(30)) == std::future_status::ready;
    }
    writer.append(record);
    writer.commit();
    committed.push_back(record.generation);
  });

  visits(learner, taught, 1, false, 99);
  commit_entered.wait();
  visits(learner, taught, 1, false, 100);
  // The next traversal steers by the learned local map; the disk has nothing yet.
  ASSERT_NE(learner.with_learned(0), nullptr);
  EXPECT_EQ(learner.with_learned(0)->features.keypoints.size(), 60u);
  EXPECT_EQ(learner.stats().commits, 0u);
  EXPECT_TRUE(read_learned(map.directory()).empty());

  release.set_value();
  learner.finish();
  EXPECT_TRUE(held_until_released) << "a step waited for the commit";
  EXPECT_EQ(committed, (std::vector<std::uint32_t>{1, 2})) << "commits out of order";
  EXPECT_EQ(learner.stats().commits, 2u);
  EXPECT_EQ(read_learned(map.directory()).at(0).generation, 2u);
}

TEST(MapLearner, ACommitThatFailedIsThrownNamingTheFile) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  MapLearner learner(map, learning(), {}, [](const LearnedLocalMap&) {
    throw std::runtime_error("no space left on device");
  });
  visit(learner, sight_of(*map.local_map(0), 0.9), 0.0);
  std::string error;
  try {
    learner.finish();
  } catch (const Error& e) {
    error = e.what();
  }
  EXPECT_NE(error.find((map.directory() / "learned.bin").string() + ": no space left on device"),
            std::string::npos) << error;
  EXPECT_NE(error.find("local map 0 "), std::string::npos) << error;
  EXPECT_THROW(learner.rethrow_write_failure(), Error);
}

TEST(MapLearner, DisabledItHandsOutTheMapAndWritesNothing) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  MapLearner learner(map, LearningSettings{}, {});
  visit(learner, sight_of(*map.local_map(0), 0.9), 0.0);
  learner.finish();
  EXPECT_EQ(learner.taught(0).get(), map.local_map(0).get());
  EXPECT_EQ(learner.with_learned(0), nullptr);
  EXPECT_FALSE(fs::exists(map.directory() / "learned.bin"));
}

// The sim, with the shipped night config (its noise seed): a map taught by day, repeated from 1 m
// at night with the vote that asks for 100 inliers. Learning keeps the alignment (no worse than
// without, within 3 cm, and below 15 cm at the second loop's end) and writes only to the map it
// repeats.
TEST(MapLearning, LearningKeepsAlignmentAtNight) {
  test::TempDir temp;
  const Config teach = Config::load(test::source_dir() / "configs/sim-oval.json");
  const PluginRegistry& registry = test::build_registry();
  const fs::path day = temp.path() / "day";
  teach_from_config(teach, registry, day);

  const auto run = [&](const char* config_file, const fs::path& dir, bool learn) {
    nlohmann::json user = read_json_file(test::source_dir() / config_file, "config", true);
    user.merge_patch({{"repeat", {{"learning", {{"enabled", learn}}}}}});
    const Config config = Config::from_json(user, config_file);
    RepeatSettings settings = repeat_settings(config);
    settings.traversals = 2;
    const Map map = Map::open(dir);
    return repeat_and_evaluate(config, registry, map, settings).loop_errors;
  };
  const char* night = "configs/sim-oval-night-learning.json";
  const fs::path night_learned = temp.path() / "night";
  fs::copy(day, night_learned);
  const auto strict_on = run(night, night_learned, true);
  const auto strict_off = run(night, day, false);
  ASSERT_EQ(strict_on.size(), 3u);
  EXPECT_LE(strict_on[2].total(), strict_off[2].total() + 0.03);
  EXPECT_LT(strict_on[2].total(), 0.15);
  EXPECT_GT(summarise(night_learned).learned_records, 0u);
  EXPECT_EQ(summarise(day).learned_records, 0u) << "a repeat without learning wrote to the map";
}

}  // namespace
}  // namespace bearnav
