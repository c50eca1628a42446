#include "runner.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <tuple>

#include "bearnav/error.hpp"
#include "bearnav/pipeline.hpp"
#include "hash.hpp"
#include "night.hpp"
#include "progress.hpp"

namespace bearnav::bench {
namespace {

using Clock = std::chrono::steady_clock;

// Runs job(i) for i in [0, count) on `threads` workers; the first exception is rethrown.
void parallel_for(size_t count, int threads, Progress& progress,
                  const std::function<void(size_t)>& job) {
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&] {
    for (size_t i; (i = next++) < count;) {
      try {
        job(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        next = count;
      }
      progress.step();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  if (failure) std::rethrow_exception(failure);
}

constexpr int kUntransformed = -1;

struct Extraction {
  int pipeline, dataset, condition, image;  // condition: an index, or -1 for the recorded image
};

struct Extracted {
  Features features;
  ExtractTiming timing;
};

}  // namespace

std::vector<int> frontend_groups(const BenchConfig& bench) {
  std::vector<int> frontend_of(bench.pipelines.size());
  std::map<std::string, int> frontend_ids;
  for (size_t p = 0; p < bench.pipelines.size(); ++p) {
    const nlohmann::json& config = bench.pipelines[p].config.json();
    const std::string key = config["feature"].dump() + config["plugin_paths"].dump();
    frontend_of[p] = frontend_ids.emplace(key, static_cast<int>(frontend_ids.size())).first->second;
  }
  return frontend_of;
}

std::vector<PairResult> run_benchmark(const BenchConfig& bench,
                                      const std::vector<Dataset>& datasets, int threads,
                                      const Selection& selected) {
  // Map images are always the recorded ones; views take the condition's transforms. An image that
  // serves as both, under the recorded condition, is extracted once.
  const std::vector<int> frontend_of = frontend_groups(bench);
  std::vector<Extraction> extractions;
  std::map<std::tuple<int, int, int, int>, size_t> extraction_of;
  auto need = [&](int p, int d, int c, int image) {
    if (c != kUntransformed && !bench.conditions[c].synthetic()) c = kUntransformed;
    const auto key = std::make_tuple(frontend_of[p], d, c, image);
    auto [it, inserted] = extraction_of.emplace(key, extractions.size());
    if (inserted) extractions.push_back({p, d, c, image});
    return it->second;
  };
  std::vector<PairResult> results;
  std::vector<std::pair<size_t, size_t>> pair_extractions;
  for (int p = 0; p < static_cast<int>(bench.pipelines.size()); ++p)
    for (int d = 0; d < static_cast<int>(datasets.size()); ++d)
      for (int c = 0; c < static_cast<int>(bench.conditions.size()); ++c)
        for (int i = 0; i < static_cast<int>(datasets[d].pairs.size()); ++i) {
          if (selected && !selected(p, d, i)) continue;
          const ImagePair& pair = datasets[d].pairs[i];
          const size_t map = need(p, d, kUntransformed, pair.map_image);
          const size_t view = need(p, d, c, pair.view_image);
          PairResult r;
          r.pipeline = p, r.dataset = d, r.condition = c, r.pair = i;
          results.push_back(r);
          pair_extractions.emplace_back(map, view);
        }

  // Plugin creation goes through the registry's shared state; one at a time keeps it simple.
  std::mutex create_mutex;
  Progress progress(extractions.size() + results.size());
  std::vector<Extracted> extracted(extractions.size());
  parallel_for(extractions.size(), threads, progress, [&](size_t job) {
    const Extraction& e = extractions[job];
    const PipelineRun& run = bench.pipelines[e.pipeline];
    std::shared_ptr<FeaturePipeline> pipeline;
    {
      std::lock_guard<std::mutex> lock(create_mutex);
      pipeline = make_pipeline(run.config, run.registry);
    }
    const Dataset& dataset = datasets[e.dataset];
    cv::Mat image = dataset.images[e.image];
    if (e.condition != kUntransformed) {
      const Condition& condition = bench.conditions[e.condition];
      image = apply_transforms(image, condition.transforms,
                               fnv1a(dataset.name + "/" + dataset.image_paths[e.image] + "/" +
                                             condition.label, bench.seed));
    }
    extracted[job].features = pipeline->extract(image, &extracted[job].timing);
  });

  parallel_for(results.size(), threads, progress, [&](size_t job) {
    PairResult& r = results[job];
    const PipelineRun& run = bench.pipelines[r.pipeline];
    std::shared_ptr<VotingStrategy> voting;
    {
      std::lock_guard<std::mutex> lock(create_mutex);
      voting = make_voting(run.config, run.registry);
    }
    const Extracted& map = extracted[pair_extractions[job].first];
    const Extracted& view = extracted[pair_extractions[job].second];
    const Dataset& dataset = datasets[r.dataset];
    const cv::Size size = dataset.images[dataset.pairs[r.pair].view_image].size();
    const Aligner aligner(nullptr, make_matching(run.config), voting);
    const AlignResult aligned = aligner.align(map.features, view.features, size);
    r.conclusive = aligned.vote.conclusive;
    r.shift_px = aligned.vote.shift_px;
    r.error_px = aligned.vote.shift_px - dataset.pairs[r.pair].shift_px;
    r.support = aligned.vote.support;
    r.considered = aligned.vote.considered;
    r.runner_up = aligned.vote.runner_up_support;
    r.matches = static_cast<int>(aligned.matches.size());
    r.map_features = static_cast<int>(map.features.keypoints.size());
    r.view_features = static_cast<int>(view.features.keypoints.size());
    r.detect_ms = map.timing.detect_ms + view.timing.detect_ms;
    r.describe_ms = map.timing.describe_ms + view.timing.describe_ms;
    r.match_ms = aligned.timing.match_ms;
    r.vote_ms = aligned.timing.vote_ms;
  });
  return results;
}

}  // namespace bearnav::bench
