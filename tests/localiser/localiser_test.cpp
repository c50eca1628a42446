// The localiser plugins: the paper's odometric choice, and the visual localiser, which must find a
// known along-path offset from the views (the taught ones, then the simulator's in closed loop,
// checked against its ground truth), move its correction smoothly, and hold it when the views say
// nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/engine.hpp"
#include "bearnav/evaluation.hpp"
#include "bearnav/localiser.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

std::shared_ptr<Localiser> make(const std::string& name, const nlohmann::json& params = {}) {
  return test::build_registry().create_as<Localiser>(
      name, PluginKind::Localiser, params.is_null() ? nlohmann::json::object() : params);
}

class Localisers : public ::testing::Test {
 public:
  static const Map& map() { return *map_; }
  static const std::filesystem::path& folder() { return dir_->path(); }
  static LocaliserInput input(double distance, const Features* view) {
    const CameraInfo& camera = map_->manifest().camera;
    return {distance, map_, view, aligner_, cv::Size(camera.width, camera.height)};
  }

 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    map_ = new Map(test::teach_sim_oval(dir_->path()));
    const Config repeat = Config::load(test::source_dir() / "configs/sim-oval-repeat.json");
    aligner_ = new Aligner(make_aligner(repeat, test::build_registry()));
  }
  static void TearDownTestSuite() {
    delete aligner_;
    delete map_;
    delete dir_;
  }
  // The features taught at local map `index`, as if the robot stood there again.
  static const Features& view_at(std::size_t index) { return map_->local_maps()[index].features; }
  static test::TempDir* dir_;
  static Map* map_;
  static Aligner* aligner_;
};
test::TempDir* Localisers::dir_ = nullptr;
Map* Localisers::map_ = nullptr;
Aligner* Localisers::aligner_ = nullptr;

TEST_F(Localisers, KindIsListedAndNamedInMessages) {
  EXPECT_STREQ(to_string(PluginKind::Localiser), "localiser");
  EXPECT_EQ(test::build_registry().find("visual", PluginKind::Localiser).kind, PluginKind::Localiser);
  try {
    test::build_registry().find("visul", PluginKind::Localiser);
    FAIL() << "a misspelt localiser was found";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("visual"), std::string::npos) << e.what();
  }
}

TEST_F(Localisers, OdometryPicksTheNearestLocalMapAndNeverCorrects) {
  const auto odometry = make("odometry");
  for (std::size_t i = 0; i < map_->local_map_count(); i += 7) {
    const double distance = map_->local_maps()[i].distance + 0.04;
    const Localisation at = odometry->localise(input(distance, &view_at(i)));
    EXPECT_EQ(at.map_index, map_->nearest_local_map(distance));
    EXPECT_EQ(at.correction, 0.0);
    EXPECT_FALSE(at.aligned);
  }
}

TEST_F(Localisers, VisualRecoversAKnownOffsetSmoothly) {
  const double max_rate = 0.2;
  const auto visual = make("visual", {{"max_rate", max_rate}});
  // The robot is really at local map i while its odometry says 0.6 m less (it started 0.6 m
  // ahead of where it thinks): the correction must reach +0.6 m.
  const double offset = 0.6;
  // While it takes up that offset the profile replays faster than the robot covers the path,
  // and at the path's pace again once the correction has caught up with the estimate.
  double previous = 0.0, previous_distance = 0.0, fastest_pace = 0.0, last_pace = 0.0;
  bool first = true;
  for (std::size_t i = 4; i + 3 < map_->local_map_count(); ++i) {
    const double distance = map_->local_maps()[i].distance - offset;
    const Localisation at = visual->localise(input(distance, &view_at(i)));
    EXPECT_GE(at.replay_pace, 1.0) << "the profile was held back at local map " << i;
    fastest_pace = std::max(fastest_pace, at.replay_pace);
    last_pace = at.replay_pace;
    EXPECT_GE(at.maps_compared, 3);
    if (!first)
      EXPECT_LE(std::abs(at.correction - previous), max_rate * (distance - previous_distance) + 1e-9)
          << "the correction jumped at local map " << i;
    EXPECT_EQ(at.map_index, map_->nearest_local_map(distance + at.correction));
    ASSERT_TRUE(at.aligned);
    previous = at.correction;
    previous_distance = distance;
    first = false;
  }
  EXPECT_NEAR(previous, offset, 0.1);
  // (1 + max_rate) / (1 + the scale error, at most 0.1)
  EXPECT_GT(fastest_pace, 1.09);
  EXPECT_EQ(last_pace, 1.0);

  visual->reset();
  EXPECT_EQ(visual->localise(input(1.0, nullptr)).correction, 0.0);
}

TEST_F(Localisers, VisualHoldsItsCorrectionWhenTheViewsSayNothing) {
  const auto visual = make("visual");
  for (std::size_t i = 4; i < 30; ++i)
    visual->localise(input(map_->local_maps()[i].distance - 0.4, &view_at(i)));
  const double learned = visual->localise(input(map_->local_maps()[30].distance - 0.4, nullptr)).correction;
  EXPECT_GT(learned, 0.2);
  // No view, then a view without features: nothing to measure, so the odometry carries on with
  // the last correction (and the learned scale error, negligible over these few centimetres).
  Features empty;
  empty.info = view_at(0).info;
  empty.descriptors = cv::Mat(0, view_at(0).descriptors.cols, view_at(0).descriptors.type());
  for (int step = 0; step < 5; ++step) {
    const double distance = map_->local_maps()[30].distance - 0.4 + 0.01 * step;
    const Localisation at = visual->localise(input(distance, step % 2 ? &empty : nullptr));
    EXPECT_NEAR(at.correction, learned, 0.01);
    EXPECT_EQ(at.map_index, map_->nearest_local_map(distance + at.correction));
  }
}

// A learning repeat's local maps are not the map's: the visual localiser must align the view with
// the ones the input's source gives. This source serves at each local map the features taught one
// local map further on, so the views, taught where the map says, are placed one local map back.
TEST_F(Localisers, VisualReadsTheLocalMapsOfTheInputsSource) {
  class OneAhead final : public LocalMapSource {
   public:
    std::shared_ptr<const LocalMap> local_map(std::size_t index) const override {
      auto local = std::make_shared<LocalMap>(*map_->local_map(index));
      local->features = map_->local_map(std::min(index + 1, map_->local_map_count() - 1))->features;
      return local;
    }
  };
  const OneAhead one_ahead;
  const auto visual = make("visual");
  const auto plain = make("visual");
  double spacing = 0.0, shifted = 0.0, unshifted = 0.0;
  std::size_t steps = 0;
  for (std::size_t i = 4; i + 3 < map_->local_map_count(); ++i, ++steps) {
    const double distance = map_->local_maps()[i].distance;
    spacing += distance - map_->local_maps()[i - 1].distance;
    LocaliserInput in = input(distance, &view_at(i));
    unshifted = plain->localise(in).correction;
    in.local_maps = &one_ahead;
    shifted = visual->localise(in).correction;
  }
  spacing /= double(steps);
  EXPECT_NEAR(unshifted, 0.0, 0.25 * spacing);
  EXPECT_NEAR(shifted, -spacing, 0.25 * spacing);
}

TEST_F(Localisers, BadParametersNameTheParameter) {
  try {
    make("visual", {{"neighbours", 0}});
    FAIL() << "neighbours 0 was accepted";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.pointer(), "/neighbours");
  }
}

// The taught distance whose ground-truth pose is nearest `pose`, searched in steps of `step` m, and
// how far to the left of that taught pose `pose` is.
struct TaughtPlace {
  double distance = 0.0, lateral = 0.0;
};

TaughtPlace nearest_taught(const Map& map, const Pose2D& pose, double step) {
  TaughtPlace nearest;
  double best = std::numeric_limits<double>::infinity();
  for (double s = 0.0; s <= map.length(); s += step) {
    const Pose2D taught = *taught_pose_at(map, s);
    const double dx = pose.x - taught.x, dy = pose.y - taught.y;
    if (std::hypot(dx, dy) < best) {
      best = std::hypot(dx, dy);
      nearest = {s, -std::sin(taught.theta) * dx + std::cos(taught.theta) * dy};
    }
  }
  return nearest;
}

// The views of a second teach whose start was moved by (x, y) m from the first's, from 2 m on
// (the correction moves at most 0.2 m per metre): the RMS of where the visual localiser places
// each against the truth, the taught distance whose ground-truth pose is nearest the view's.
double place_error_rms(const std::string& name, double x, double y, const nlohmann::json& params) {
  nlohmann::json json = nlohmann::json::parse(
      R"({"feature": {"detector": "orb"}, "teach": {"map_spacing": 0.2},
          "robot": {"name": "sim", "params": {"path": "oval"}}})");
  json["robot"]["params"]["start_offset"] = {{"x", x}, {"y", y}, {"theta", 0.0}};
  const std::filesystem::path folder = Localisers::folder() / name;
  if (!std::filesystem::exists(folder))
    teach_from_config(Config::from_json(json, "localiser test"), test::build_registry(), folder);
  const Map views = Map::load(folder);
  const auto visual = make("visual", params);
  double squares = 0.0;
  int checked = 0;
  for (std::size_t k = 2; k + 3 < views.local_map_count(); ++k) {
    const LocalMap& view = views.local_maps()[k];
    const Localisation at = visual->localise(Localisers::input(view.distance, &view.features));
    if (view.distance < 2.0) continue;
    const double error = view.distance + at.correction -
                         nearest_taught(Localisers::map(), *view.ground_truth, 0.002).distance;
    squares += error * error;
    ++checked;
  }
  EXPECT_GT(checked, 20);
  return std::sqrt(squares / std::max(1, checked));
}

// A second teach started 0.1 m further along the path, half a local map spacing: its views lie
// between two taught local maps, where only parallax says how far between. On the path itself the
// bearings, which move more than the heights, place it best.
TEST_F(Localisers, VisualPlacesAViewBetweenLocalMapsByParallax) {
  const double by_heights = place_error_rms("ahead", 0.1, 0.0, nlohmann::json::object());
  const double by_bearings = place_error_rms("ahead", 0.1, 0.0, {{"parallax_from", "bearings"}});
  const double by_scores = place_error_rms("ahead", 0.1, 0.0, {{"parallax", false}});
  std::cout << "place error, RMS: by the features' heights " << by_heights << " m, by their "
            << "bearings " << by_bearings << " m, by the scores alone " << by_scores << " m"
            << std::endl;
  EXPECT_LT(by_bearings, 0.03);
  EXPECT_LT(by_bearings, by_scores);
  EXPECT_LT(by_heights, 0.04);
}

// A second teach started 0.1 m ahead and 0.15 m to the right, which on the half circles is
// sideways, outward on the first and inward on the second: all landmarks stand on one side there,
// and a sideways offset moves the features' bearings as advancing does, but not their heights.
TEST_F(Localisers, VisualPlacesAViewBesideThePathByTheFeaturesHeights) {
  const double by_heights = place_error_rms("beside", 0.1, -0.15, nlohmann::json::object());
  const double by_bearings = place_error_rms("beside", 0.1, -0.15, {{"parallax_from", "bearings"}});
  std::cout << "place error beside the path, RMS: by the features' heights " << by_heights
            << " m, by their bearings " << by_bearings << " m" << std::endl;
  EXPECT_LT(by_heights, 0.04);
  EXPECT_LT(by_heights, 0.7 * by_bearings);
}

// The oval's teach stopped a little past its start. The truth is the distance at which the
// taught path comes back to the first local map's place: the last local map's, less how far past
// the first's ground-truth pose, along its heading, the last's lies. A path whose end sees another
// scene than its start does not close.
TEST_F(Localisers, VisualFindsWhereAClosedPathMeetsItsStart) {
  const auto visual = make("visual");
  visual->reset();
  const std::optional<double> closes = visual->closes_at(input(0.0, nullptr));
  ASSERT_TRUE(closes) << "the oval closes";
  const LocalMap& first = map().local_maps().front();
  const LocalMap& last = map().local_maps().back();
  const Pose2D a = *first.ground_truth, b = *last.ground_truth;
  const double past = (b.x - a.x) * std::cos(a.theta) + (b.y - a.y) * std::sin(a.theta);
  std::cout << "the oval closes at " << *closes << " m, the truth " << last.distance - past
            << " m; the operator stopped at " << map().repeat_length() << " m" << std::endl;
  EXPECT_NEAR(*closes, last.distance - past, 0.02);
  EXPECT_LT(*closes, map().repeat_length());

  const nlohmann::json open = nlohmann::json::parse(
      R"({"feature": {"detector": "orb"}, "teach": {"map_spacing": 0.2},
          "robot": {"name": "sim", "params": {"path": [
            {"linear": 0.3, "angular": 0.0, "length": 2.0},
            {"linear": 0.3, "angular": 0.3, "length": 2.0},
            {"linear": 0.3, "angular": 0.0, "length": 2.0}]}}})");
  const std::filesystem::path open_folder = folder() / "open";
  teach_from_config(Config::from_json(open, "localiser test"), test::build_registry(), open_folder);
  const Map path = Map::load(open_folder);
  LocaliserInput on_open = input(0.0, nullptr);
  on_open.map = &path;
  visual->reset();
  EXPECT_FALSE(visual->closes_at(on_open)) << "a path that turns away closed";
}

// Closed loop on the simulator: the repeat's odometry over-reads the distance by 15 % where the
// teach's did by 2 % (the sim's scale_error), so the odometric distance runs ahead of the true
// place by about 13 % of the distance travelled. The true place is the taught distance whose
// ground-truth pose is nearest the robot's; the visual localiser's correction must follow the true
// offset within 10 cm, where the odometry localiser's error is the whole offset.
double true_offset(const Map& map, const TelemetryRecord& r) {
  return nearest_taught(map, *r.ground_truth, 0.005).distance - (r.distance - r.distance_correction);
}

// One loop of the oval for each of three noise seeds, whose checked stretch holds its second half
// circle: there the views of two neighbouring local maps differ by a turn of 0.17 rad. A parallax
// fit started from the vote's inliers measured the place of the local map it compared the view
// with, wherever the robot was between two: over these steps its correction was off by 0.043 m
// RMS and by up to 0.114 m (visual 1.2.0), against 0.024 m RMS from the densest line (1.3.1) and
// 0.016 m by the features' heights (1.4.0).
TEST_F(Localisers, VisualFollowsTheTrueOffsetInClosedLoop) {
  double squares = 0.0;
  int checked = 0;
  for (const int seed : {3, 4, 5}) {
    nlohmann::json json = {
        {"feature", {{"detector", "orb"}}},
        {"robot", {{"name", "sim"}, {"params", {{"path", "oval"}, {"noise_seed", seed},
                                                {"odometry", {{"scale_error", 0.15}}}}}}},
        {"localiser", "visual"}};
    const Config config = Config::from_json(json, "localiser test");
    RepeatSettings settings = repeat_settings(config);
    settings.traversals = 1;
    std::vector<TelemetryRecord> steps;
    RunHooks hooks;
    hooks.on_step = [&](const StepSnapshot& s) { steps.push_back(*s.record); };
    repeat_from_config(config, test::build_registry(), *map_, settings, hooks);
    ASSERT_GT(steps.size(), 200u);
    // From 3.5 m on (the offset has grown beyond 0.2 m) to the last straight: every step within
    // 10 cm of the truth.
    for (const TelemetryRecord& r : steps) {
      if (r.distance < 3.5 || r.distance > 9.5) continue;
      const double truth = true_offset(*map_, r);
      EXPECT_LT(truth, -0.2) << "the set-up lost its offset";
      EXPECT_NEAR(r.distance_correction, truth, 0.1)
          << "seed " << seed << ", at " << r.distance << " m";
      EXPECT_GE(r.maps_compared, 3);
      squares += (r.distance_correction - truth) * (r.distance_correction - truth);
      ++checked;
    }
  }
  ASSERT_GT(checked, 500);
  const double rms = std::sqrt(squares / checked);
  std::cout << "correction against the true offset, RMS over " << checked << " steps: " << rms
            << " m" << std::endl;
  EXPECT_LT(rms, 0.035);
}

// Repeats of the oval with the default frontend, from the path's start, seeds 3 to 6, from 1 m
// on. Steering by the vote alone, the robot wanders a few centimetres to either side: the
// sideways offsets the views measured must follow the truth (they read it about halved, the
// taught depths being noisy); steering toward the path by them as well (a lookahead of 0.3 m),
// the robot must keep nearer the path.
TEST_F(Localisers, VisualMeasuresHowFarBesideThePathTheRobotIs) {
  const std::filesystem::path taught = folder() / "agast-brief";
  nlohmann::json teach = nlohmann::json::parse(
      R"({"feature": {"detector": "agast", "descriptor": "brief"}, "teach": {"map_spacing": 0.2},
          "robot": {"name": "sim", "params": {"path": "oval", "odometry": {"slip_noise": 0.0}}},
          "map": {"fsync": false}})");
  if (!std::filesystem::exists(taught))
    teach_from_config(Config::from_json(teach, "localiser test"), test::build_registry(), taught);
  const Map map = Map::load(taught);
  double beside_rms[2] = {0.0, 0.0};
  for (const int steer : {0, 1}) {
    double beside = 0.0, measured_sum = 0.0, truth_sum = 0.0, product = 0.0, measured_squares = 0.0,
           truth_squares = 0.0;
    int all = 0, measured = 0, sided = 0, same_side = 0;
    for (const int seed : {3, 4, 5, 6}) {
      nlohmann::json repeat = teach;
      repeat["robot"]["params"] = {{"path", "oval"}, {"noise_seed", seed}};
      repeat["localiser"] = "visual";
      const Config config = Config::from_json(repeat, "localiser test");
      RepeatSettings settings = repeat_settings(config);
      settings.traversals = 1;
      settings.lateral_lookahead = steer ? 0.3 : 0.0;
      std::vector<TelemetryRecord> steps;
      RunHooks hooks;
      hooks.on_step = [&](const StepSnapshot& s) { steps.push_back(*s.record); };
      repeat_from_config(config, test::build_registry(), map, settings, hooks);
      for (const TelemetryRecord& r : steps) {
        if (r.distance < 1.0) continue;
        const double truth = nearest_taught(map, *r.ground_truth, 0.005).lateral;
        beside += truth * truth, ++all;
        if (!r.lateral) continue;
        ++measured;
        measured_sum += *r.lateral, truth_sum += truth, product += *r.lateral * truth;
        measured_squares += *r.lateral * *r.lateral, truth_squares += truth * truth;
        if (std::abs(truth) < 0.02) continue;
        ++sided;
        same_side += (*r.lateral > 0.0) == (truth > 0.0);
      }
    }
    beside_rms[steer] = std::sqrt(beside / all);
    ASSERT_GT(measured, all / 2);
    const double n = measured;
    const double covariance = product / n - measured_sum / n * truth_sum / n;
    const double measured_variance = measured_squares / n - std::pow(measured_sum / n, 2);
    const double truth_variance = truth_squares / n - std::pow(truth_sum / n, 2);
    const double correlation = covariance / std::sqrt(measured_variance * truth_variance);
    std::cout << (steer ? "steering toward the path: " : "steering by the vote: ") << measured
              << " of " << all << " steps measured the side, correlation with the truth "
              << correlation << ", the truth per metre measured " << covariance / measured_variance
              << "; the right side in " << same_side << " of " << sided
              << " more than 2 cm beside; the robot " << beside_rms[steer]
              << " m RMS beside the path" << std::endl;
    if (steer) continue;
    EXPECT_GT(correlation, 0.5);
    EXPECT_GE(same_side, sided * 3 / 4);
  }
  EXPECT_LT(beside_rms[1], 0.9 * beside_rms[0]);
}

}  // namespace
}  // namespace bearnav
