#include <gtest/gtest.h>

#include "bearnav/engine.hpp"
#include "bearnav/evaluation.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

// The paper's claim in closed loop on the simulator, with the shipped oval configs: from 1 m off
// the start, profile + vision brings the robot back to the path within a few loops, while the
// profile alone keeps (and adds to) the error.
class ClosedLoop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    map_ = new Map(test::teach_sim_oval(dir_->path()));
  }
  static void TearDownTestSuite() {
    delete map_;
    delete dir_;
  }
  static ClosedLoopRecord run(RepeatMode mode) {
    const Config config = Config::load(test::source_dir() / "configs/sim-oval-repeat.json");
    RepeatSettings settings = repeat_settings(config);
    settings.mode = mode;
    settings.traversals = 5;
    return repeat_and_evaluate(config, test::build_registry(), *map_, settings);
  }
  static test::TempDir* dir_;
  static Map* map_;
};
test::TempDir* ClosedLoop::dir_ = nullptr;
Map* ClosedLoop::map_ = nullptr;

TEST_F(ClosedLoop, ProfileAndVisionConvergesFromOneMetre) {
  const ClosedLoopRecord record = run(RepeatMode::ProfileAndVision);
  ASSERT_EQ(record.loop_errors.size(), 6u);
  EXPECT_NEAR(record.loop_errors.front().total(), 1.0, 1e-6);
  EXPECT_LT(record.loop_errors.back().total(), 0.2);
  EXPECT_LT(record.loop_errors[2].total(), record.loop_errors[1].total());
}

TEST_F(ClosedLoop, ProfileAloneDoesNotConverge) {
  const ClosedLoopRecord record = run(RepeatMode::ProfileOnly);
  ASSERT_EQ(record.loop_errors.size(), 6u);
  EXPECT_GT(record.loop_errors.back().total(), 0.5);
}

}  // namespace
}  // namespace bearnav
