// Matching and voting costs per frame, the parts of the repeat loop that scale with the number of
// features but not with the frontend. Run: build/bin/bearnav_micro_bench
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "bearnav/pipeline.hpp"
#include "bearnav/registry.hpp"

namespace {

// Two feature sets of `count` keypoints on a 1024x384 image, where a third of the view's
// descriptors are noisy copies of map descriptors displaced by 40 px, the rest unrelated: roughly
// the structure of a real pair.
std::pair<bearnav::Features, bearnav::Features> feature_sets(int count, int type, int length,
                                                             int norm) {
  cv::RNG rng(7);
  bearnav::Features map, view;
  for (bearnav::Features* f : {&map, &view}) {
    f->info = {norm, type, length};
    f->descriptors.create(count, length, type);
    if (type == CV_8U) rng.fill(f->descriptors, cv::RNG::UNIFORM, 0, 256);
    else rng.fill(f->descriptors, cv::RNG::NORMAL, 0, 1);
  }
  for (int i = 0; i < count; ++i) {
    const cv::Point2f at(rng.uniform(0.f, 1024.f), rng.uniform(0.f, 384.f));
    map.keypoints.emplace_back(at, 7.f);
    view.keypoints.emplace_back(at + cv::Point2f(40.f, rng.uniform(-3.f, 3.f)), 7.f);
    if (i % 3 == 0) {
      map.descriptors.row(i).copyTo(view.descriptors.row(i));
      if (type == CV_8U) view.descriptors.at<uchar>(i, 0) ^= 0x11;
      else view.descriptors.at<float>(i, 0) += 0.05f;
    }
  }
  return {map, view};
}

void run_matching(benchmark::State& state, int type, int length, int norm) {
  const int count = static_cast<int>(state.range(0));
  const auto [map, view] = feature_sets(count, type, length, norm);
  bearnav::MatchingParams params;
  params.ratio = state.range(1) ? 0.8 : 1.0;
  params.cross_check = state.range(2) != 0;
  size_t matched = 0;
  for (auto _ : state) {
    auto matches = bearnav::match_features(map, view, params);
    matched = matches.size();
    benchmark::DoNotOptimize(matches.data());
  }
  state.counters["matches"] = static_cast<double>(matched);
  state.SetLabel(std::to_string(count) + " vs " + std::to_string(count));
}

void BM_MatchBinaryHamming(benchmark::State& state) {
  run_matching(state, CV_8U, 32, cv::NORM_HAMMING);
}
void BM_MatchFloatL2(benchmark::State& state) { run_matching(state, CV_32F, 64, cv::NORM_L2); }

// Arguments: features per image, ratio test on, cross-check on.
BENCHMARK(BM_MatchBinaryHamming)->Args({500, 1, 0})->Args({500, 0, 1})->Args({1600, 0, 1})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MatchFloatL2)->Args({500, 1, 0})->Args({500, 0, 1})->Args({1600, 0, 1})
    ->Unit(benchmark::kMicrosecond);

void BM_HistogramVoting(benchmark::State& state) {
  const bearnav::PluginRegistry registry({BEARNAV_MICRO_PLUGIN_DIR});
  auto voting = registry.create_as<bearnav::VotingStrategy>("histogram",
                                                            bearnav::PluginKind::Voting,
                                                            nlohmann::json::object());
  const auto [map, view] = feature_sets(static_cast<int>(state.range(0)), CV_8U, 32,
                                        cv::NORM_HAMMING);
  std::vector<bearnav::Match> matches;
  for (size_t i = 0; i < map.keypoints.size(); ++i)
    matches.push_back({map.keypoints[i].pt, view.keypoints[(i * 7) % view.keypoints.size()].pt,
                       10.f});
  for (auto _ : state) benchmark::DoNotOptimize(voting->vote(matches, {1024, 384}));
  state.SetLabel(std::to_string(matches.size()) + " matches");
}
BENCHMARK(BM_HistogramVoting)->Arg(100)->Arg(500)->Arg(1600)->Unit(benchmark::kMicrosecond);

}  // namespace

// One OpenCV thread: the figures are the cost on one core, comparable between machines and
// independent of what else the robot's computer is running.
int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
