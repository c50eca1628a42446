#include <gtest/gtest.h>

#include <future>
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
// matched wrongly to taught features (at another shift). `confidence` is what the vote reports.
struct Sight {
  Features view;
  AlignResult aligned;
};
Sight sight_of(const LocalMap& taught, double confidence) {
  constexpr float kShift = 10.f;
  Sight s;
  const Features fresh = test::random_features(12, 99, 40, 240);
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

// One pass through local map 0, closed by the first step at local map 1.
void visit(MapLearner& learner, const Sight& sight, double distance) {
  learner.observe(step_at(0, distance), sight.view, sight.aligned);
  learner.observe(step_at(1, distance + 0.6), Features{}, AlignResult{});
}

TEST(MapLearner, RatesFeaturesAndAddsWhatTheViewSawShiftedIntoTheMap) {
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
  for (int i = 0; i < 40; ++i) {
    EXPECT_EQ(record.origins[i], FeatureOrigin::Taught);
    EXPECT_EQ(record.ratings[i], i < 28 ? 1.f : -1.f) << "feature " << i;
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
  // The repeat's next traversal sees what was learned.
  EXPECT_EQ(learner.local_map(0)->features.keypoints.size(), 50u);
  EXPECT_EQ(Map::load(map.directory()).local_map(0)->features.keypoints.size(), 50u);
}

TEST(MapLearner, FeaturesThatKeepFailingAreRetired) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  const Sight sight = sight_of(*map.local_map(0), 0.9);
  {
    MapLearner learner(map, learning(), {});
    for (int pass = 0; pass < 2; ++pass) visit(learner, sight, 2.0 * pass);
    learner.finish();
  }
  // A later run goes on from the ratings the map holds.
  const Map reloaded = Map::load(map.directory());
  MapLearner learner(reloaded, learning(), {});
  visit(learner, sight, 0.0);
  learner.finish();
  const LearnedLocalMap record = read_learned(map.directory()).at(0);
  EXPECT_EQ(record.generation, 3u);
  int taught = 0;
  for (std::size_t i = 0; i < record.origins.size(); ++i)
    if (record.origins[i] == FeatureOrigin::Taught) {
      ++taught;
      EXPECT_EQ(record.ratings[i], 3.f);
    }
  EXPECT_EQ(taught, 28) << "the 12 taught features no view showed again are gone after 3 visits";
  const std::size_t count = learner.local_map(0)->features.keypoints.size();
  EXPECT_EQ(count, record.features.keypoints.size());
  EXPECT_LE(count, 80u) << "more than `capacity` views' worth of features";
}

TEST(MapLearner, LearnsNothingFromVotesThatAreNotSure) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  const Sight sight = sight_of(*map.local_map(0), 0.3);  // below min_confidence
  MapLearner learner(map, learning(), {});
  visit(learner, sight, 0.0);
  learner.finish();
  EXPECT_TRUE(read_learned(map.directory()).empty());
  EXPECT_EQ(learner.local_map(0)->features.keypoints.size(), 40u);
}

// The control step hands what it learned to the learner's writer and goes on. The first commit is
// held here until the test has driven a second visit, which a step that waited for its commits
// could not do: the hold is bounded only so that such a learner fails this test instead of
// hanging it.
TEST(MapLearner, TheStepGoesOnWhileACommitIsHeld) {
  test::TempDir temp;
  const Map map = write_map(temp.path() / "map");
  const Sight sight = sight_of(*map.local_map(0), 0.9);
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

  visit(learner, sight, 0.0);
  commit_entered.wait();
  visit(learner, sight, 2.0);
  // The learned local map is what the repeat steers by at once; the disk has nothing yet.
  EXPECT_EQ(learner.local_map(0)->features.keypoints.size(), 60u);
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
  EXPECT_EQ(learner.local_map(0).get(), map.local_map(0).get());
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
