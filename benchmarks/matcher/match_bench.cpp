// `bearnav match-bench`: each path of the brute-force matcher next to cv::BFMatcher in the same
// run, on 1600 x 1600 binary and float descriptors, and the whole repeat step (extract the view, match it
// against the map's features, vote) at 640x480 with 1600 features per frontend, on one thread.
#include <opencv2/core/utility.hpp>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "bearnav/cli_args.hpp"
#include "bearnav/config.hpp"
#include "bearnav/error.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/matcher.hpp"
#include "bearnav/synthetic.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int kFeatures = 1600;
constexpr double kNoLimit = std::numeric_limits<double>::infinity();

struct Timing {
  double median_ms;
  double min_ms;
};

// The first run pays for page faults and lazily built tables and is not counted.
Timing time_runs(int repeats, const std::function<void()>& run) {
  std::vector<double> ms;
  for (int i = 0; i <= repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    run();
    const auto stop = std::chrono::steady_clock::now();
    if (i > 0) ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
  }
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], ms.front()};
}

// This thread's CPU time: on a shared machine a step's wall time includes waiting for a core,
// which this leaves out.
double thread_cpu_ms() {
  timespec now{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return double(now.tv_sec) * 1e3 + double(now.tv_nsec) * 1e-6;
}

struct ImagePair {
  std::string label;
  cv::Mat map;
  cv::Mat view;
};

// Two images 0.6 m apart on the Spot robot's taught route (its 640x480 camera), or the built-in
// pair when the shared datasets are absent.
ImagePair image_pair(const fs::path& datasets) {
  const fs::path route = datasets / "spot-courtyard/bearnav2-map";
  const fs::path map = route / "30.622272491455078.jpg", view = route / "31.24746322631836.jpg";
  if (fs::exists(map) && fs::exists(view))
    return {"spot-courtyard 30.6 m / 31.2 m", bearnav::read_gray_image(map),
            bearnav::read_gray_image(view)};
  std::printf("(%s not found: using the built-in 640x480 pair)\n", route.string().c_str());
  const bearnav::SyntheticPair pair = bearnav::synthetic_pair({640, 480}, 25, 3);
  return {"built-in pair", pair.map, pair.view};
}

// 1600 random descriptors per image, spread over 640x480: 32 bytes (Hamming) or 64 floats (L2).
std::pair<bearnav::Features, bearnav::Features> random_sets(bool binary) {
  cv::RNG rng(14);
  bearnav::Features map, view;
  for (bearnav::Features* f : {&map, &view}) {
    f->info = binary ? bearnav::DescriptorInfo{cv::NORM_HAMMING, CV_8U, 32}
                     : bearnav::DescriptorInfo{cv::NORM_L2, CV_32F, 64};
    f->descriptors.create(kFeatures, f->info.length, f->info.type);
    if (binary) rng.fill(f->descriptors, cv::RNG::UNIFORM, 0, 256);
    else rng.fill(f->descriptors, cv::RNG::NORMAL, 0, 1);
    for (int i = 0; i < kFeatures; ++i)
      f->keypoints.emplace_back(cv::Point2f(rng.uniform(0.f, 640.f), rng.uniform(0.f, 480.f)), 7.f);
  }
  return {map, view};
}

struct Frontend {
  std::string label;
  nlohmann::json feature;
  bool whole_step;  // the goal covers the binary frontends' whole step
};

// The bench's settings at 1600 features (configs/bench/frontends.json).
std::vector<Frontend> frontends() {
  return {
      {"agast+brief",
       {{"detector", {{"name", "agast"}, {"params", {{"max_features", kFeatures}}}}},
        {"descriptor", "brief"}},
       true},
      {"orb",
       {{"detector",
         {{"name", "orb"}, {"params", {{"max_features", kFeatures}, {"score", "fast"}}}}}},
       true},
      {"upright surf",
       {{"detector",
         {{"name", "surf"},
          {"params", {{"max_features", kFeatures}, {"upright", true}, {"hessian_threshold", 1}}}}}},
       false},
  };
}

void print_paths(const std::string& set, const bearnav::Features& map,
                 const bearnav::Features& view, int repeats) {
  for (const double limit : {kNoLimit, 100.0}) {
    bearnav::MatchingParams params;
    params.ratio = 1.0;
    params.max_vertical_px = limit;
    std::vector<std::pair<std::string, Timing>> rows;
    for (const auto& path : bearnav::match_paths())
      rows.emplace_back(path, time_runs(repeats, [&] {
                          bearnav::match_features_on(path, map, view, params);
                        }));
    const double reference = rows.back().second.median_ms;  // opencv
    for (const auto& [path, t] : rows)
      std::printf("%-22s %5zu x %-5zu %-9s %-8s %9.3f %9.3f %9.1fx\n", set.c_str(),
                  view.keypoints.size(), map.keypoints.size(),
                  std::isinf(limit) ? "none" : "100 px", path.c_str(), t.median_ms, t.min_ms,
                  reference / t.median_ms);
  }
}

}  // namespace

int main(int argc, char** argv) {
  bearnav::cli::Args args(
      "bearnav match-bench [--repeats N] [--datasets DIR]",
      "Times every path of the brute-force matcher this CPU runs next to cv::BFMatcher (path "
      "'opencv') on 1600 x 1600 descriptors (random binary and float, and AGAST+BRIEF, ORB and "
      "upright SURF from a 640x480 pair), without and with the 100 px vertical limit (matching's prune_vertical); then the "
      "whole repeat step (extract the view, match against the map's features, vote) at 640x480 "
      "with 1600 features for AGAST+BRIEF and ORB on each path. One thread; median and minimum "
      "of N runs.");
  args.option("repeats", "N", "timed runs per case", "31")
      .option("datasets", "DIR", "the shared datasets (for the Spot robot's 640x480 images)",
              "../shared/datasets");
  int repeats = 0;
  fs::path datasets;
  try {
    if (!args.parse(argc, argv)) return 0;
    repeats = args.get_int("repeats");
    datasets = args.get("datasets");
    if (repeats < 1) throw bearnav::Error("--repeats: expected a positive number");
  } catch (const bearnav::Error& e) {
    std::fprintf(stderr, "bearnav match-bench: %s\n", e.what());
    return 2;
  }
  cv::setNumThreads(1);
  try {
    const ImagePair pair = image_pair(datasets);
    const bearnav::Config base = bearnav::Config::builtin_default();
    const bearnav::PluginRegistry registry = bearnav::make_registry(base);
    const auto voting = bearnav::make_voting(base, registry);

    std::printf("matcher paths on this CPU:");
    for (const auto& p : bearnav::match_paths()) std::printf(" %s", p.c_str());
    std::printf("\n\nmatching (no ratio test, no cross-check; ms per image pair, 1 thread)\n");
    std::printf("%-22s %-13s %-9s %-8s %9s %9s %10s\n", "descriptors", "view x map", "v. limit",
                "path", "median", "min", "vs opencv");
    for (bool binary : {true, false}) {
      const auto [random_map, random_view] = random_sets(binary);
      print_paths(binary ? "random 32 B" : "random 64 floats", random_map, random_view, repeats);
    }

    struct Extracted {
      Frontend frontend;
      std::shared_ptr<bearnav::FeaturePipeline> pipeline;
      bearnav::Features map;
    };
    std::vector<Extracted> extracted;
    for (const auto& frontend : frontends()) {
      const auto config =
          bearnav::Config::from_json({{"feature", frontend.feature}}, "match-bench " + frontend.label);
      auto pipeline = bearnav::make_pipeline(config, registry);
      // an adaptive threshold settles over the frames of a route, as in a repeat
      for (int i = 0; i < 5; ++i) pipeline->extract(pair.map);
      bearnav::Features map = pipeline->extract(pair.map);
      print_paths(frontend.label + " 640x480", map, pipeline->extract(pair.view), repeats);
      if (frontend.whole_step) extracted.push_back({frontend, pipeline, std::move(map)});
    }

    std::printf("\nwhole step at 640x480 (%s): extract the view, match against the map's "
                "features, vote; ms, median of %d, 1 thread\n",
                pair.label.c_str(), repeats);
    std::printf("%-12s %-9s %-8s %9s %9s %9s %9s %9s %9s %8s\n", "frontend", "v. limit", "path",
                "extract", "match", "vote", "step", "min step", "CPU step", "shift");
    for (const auto& e : extracted)
      for (const double limit : {kNoLimit, voting->max_vertical_displacement()})
      for (const auto& path : bearnav::match_paths()) {
        bearnav::MatchingParams params;
        params.ratio = 1.0;
        params.max_vertical_px = limit;
        std::vector<double> extract_ms, match_ms, vote_ms, cpu_ms;
        bearnav::VoteResult vote;
        const Timing step = time_runs(repeats, [&] {
          const double cpu0 = thread_cpu_ms();
          const auto t0 = std::chrono::steady_clock::now();
          const bearnav::Features view = e.pipeline->extract(pair.view);
          const auto t1 = std::chrono::steady_clock::now();
          const auto matches = bearnav::match_features_on(path, e.map, view, params);
          const auto t2 = std::chrono::steady_clock::now();
          vote = voting->vote(matches, pair.view.size());
          const auto t3 = std::chrono::steady_clock::now();
          extract_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
          match_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
          vote_ms.push_back(std::chrono::duration<double, std::milli>(t3 - t2).count());
          cpu_ms.push_back(thread_cpu_ms() - cpu0);
        });
        auto med = [](std::vector<double> v) {
          std::sort(v.begin(), v.end());
          return v[v.size() / 2];
        };
        std::printf("%-12s %-9s %-8s %9.3f %9.3f %9.3f %9.3f %9.3f %9.3f %+8.1f\n",
                    e.frontend.label.c_str(), std::isinf(limit) ? "none" : "100 px", path.c_str(),
                    med(extract_ms), med(match_ms), med(vote_ms), step.median_ms, step.min_ms,
                    med(cpu_ms), vote.shift_px);
      }
  } catch (const bearnav::Error& e) {
    std::fprintf(stderr, "bearnav match-bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
