// How long a long map takes to load: the repeat loads the whole map before the robot moves.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <stdexcept>
#include <string>

#include "bearnav/cli_args.hpp"
#include "bearnav/error.hpp"
#include "bearnav/map.hpp"
#include "bearnav/random.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

bearnav::LocalMap random_local_map(double distance, int features, bearnav::SplitMix64& random) {
  bearnav::LocalMap local_map;
  local_map.distance = distance;
  local_map.odometry_pose = {distance, 0.0, 0.0};
  local_map.ground_truth = local_map.odometry_pose;
  for (int i = 0; i < features; ++i)
    local_map.features.keypoints.emplace_back(
        cv::Point2f(float(random.next() % 1024), float(random.next() % 384)), 31.f,
        float(random.next() % 360), float(random.next() % 1000) * 1e-4f, int(random.next() % 8));
  local_map.features.descriptors.create(features, 32, CV_8U);
  for (std::size_t i = 0; i < local_map.features.descriptors.total(); i += 8) {
    const std::uint64_t bits = random.next();
    std::memcpy(local_map.features.descriptors.data + i, &bits, 8);
  }
  local_map.thumbnail = cv::Mat(24, 64, CV_8UC1, cv::Scalar(128));
  return local_map;
}

struct LoadTime {
  double wall_s = 0.0;
  double cpu_s = 0.0;
  std::size_t features = 0;
};

LoadTime time_load(const fs::path& dir) {
  LoadTime time;
  const auto start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  const bearnav::Map map = bearnav::Map::load(dir);
  time.wall_s = seconds_since(start);
  time.cpu_s = double(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  for (const auto& local_map : map.local_maps()) time.features += local_map.features.keypoints.size();
  return time;
}

// A load in a fresh process, as `bearnav repeat` does it: in this process the heap already holds
// pages that earlier loads faulted in and freed, which hides most of the cost of allocating.
LoadTime time_load_in_fresh_process(const fs::path& dir) {
  const std::string command = "'" + fs::read_symlink("/proc/self/exe").string() +
                              "' --load-once '" + dir.string() + "'";
  FILE* child = ::popen(command.c_str(), "r");
  LoadTime time;
  if (!child || std::fscanf(child, "%lf %lf %zu", &time.wall_s, &time.cpu_s, &time.features) != 3 ||
      ::pclose(child) != 0)
    throw std::runtime_error("the load in a fresh process failed: " + command);
  return time;
}

// The positive integer option `name`.
int count_option(const bearnav::cli::Args& args, const std::string& name) {
  const int value = args.get_int(name);
  if (value < 1) throw bearnav::Error("--" + name + ": expected an integer >= 1, got '" +
                                      args.get(name) + "'");
  return value;
}

int run(int argc, char** argv) {
  bearnav::cli::Args args(
      "bearnav map-bench [--maps N] [--features N] [--dir DIR]",
      "Writes a long random map (by default 1 km: 5,000 local maps of 500 ORB-sized features) into "
      "DIR, times loading it in fresh processes and in this one, and deletes it.");
  args.option("maps", "N", "local maps, 0.2 m apart", "5000")
      .option("features", "N", "features per local map", "500")
      .option("dir", "DIR", "where the map is written (default: bearnav-map-bench in the "
              "temporary folder)")
      .option("load-once", "DIR",
              "load the map in DIR once and print wall s, CPU s and feature count (what the "
              "timed fresh processes run)");
  if (!args.parse(argc, argv)) return 0;
  if (const auto map_dir = args.get_optional("load-once")) {
    const LoadTime time = time_load(*map_dir);
    std::printf("%.6f %.6f %zu\n", time.wall_s, time.cpu_s, time.features);
    return 0;
  }
  const int maps = count_option(args, "maps");
  const int features = count_option(args, "features");
  const fs::path dir =
      args.get_optional("dir").value_or((fs::temp_directory_path() / "bearnav-map-bench").string());
  fs::remove_all(dir);

  bearnav::MapManifest manifest;
  manifest.frontend = "orb";
  manifest.detector = {{"name", "orb"}, {"params", nlohmann::json::object()}};
  manifest.descriptor = manifest.detector;
  manifest.descriptor_info = {cv::NORM_HAMMING, CV_8U, 32};
  manifest.camera = {1024, 384, 1.0};
  manifest.robot = {{"name", "benchmark"}};

  bearnav::SplitMix64 random(42);
  const auto write_start = Clock::now();
  {
    bearnav::MapWriter writer(dir, manifest);
    writer.add_profile_entry({0.0, 0.5, 0.0});
    for (int i = 0; i < maps; ++i) writer.add_local_map(random_local_map(0.2 * i, features, random));
    writer.finish(0.2 * maps);
  }
  const double write_s = seconds_since(write_start);

  constexpr int kRuns = 5;
  struct Figures {
    std::vector<double> wall_s, cpu_s;
    std::size_t features = 0;
  };
  auto record = [](Figures& figures, const LoadTime& time) {
    figures.wall_s.push_back(time.wall_s);
    figures.cpu_s.push_back(time.cpu_s);
    figures.features = time.features;
  };
  Figures in_process, fresh;
  for (int run = 0; run < kRuns; ++run) {
    record(fresh, time_load_in_fresh_process(dir));
    record(in_process, time_load(dir));
  }
  for (Figures* figures : {&in_process, &fresh}) {
    std::sort(figures->wall_s.begin(), figures->wall_s.end());
    std::sort(figures->cpu_s.begin(), figures->cpu_s.end());
  }
  const std::size_t loaded_features = fresh.features;
  const bearnav::MapSummary summary = bearnav::summarise(dir);

  std::cout << std::fixed << std::setprecision(3) << "map:        " << dir.string() << "\n"
            << "path:       " << summary.manifest.path_length / 1000.0 << " km, " << maps
            << " local maps x " << features << " features (" << loaded_features
            << " loaded)\n"
            << "size:       " << summary.bytes_on_disk / 1e6 << " MB\n"
            << "write:      " << write_s << " s (built in memory and written, one commit)\n"
            << "load:       min " << fresh.wall_s.front() << " s, median " << fresh.wall_s[kRuns / 2]
            << " s, max " << fresh.wall_s.back() << " s over " << kRuns
            << " loads, each in a fresh process (page cache warm), every record's CRC32C checked\n"
            << "load cpu:   median " << fresh.cpu_s[kRuns / 2]
            << " s of CPU time, all threads (wall time grows when other work shares the cores)\n"
            << "reload:     min " << in_process.wall_s.front() << " s, median "
            << in_process.wall_s[kRuns / 2] << " s, cpu median " << in_process.cpu_s[kRuns / 2]
            << " s: loads in this process, whose heap is already faulted in\n"
            << "throughput: " << summary.bytes_on_disk / 1e6 / fresh.wall_s[kRuns / 2]
            << " MB/s (fresh process)\n";
  fs::remove_all(dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bearnav map-bench: %s\n", e.what());
    return 2;
  }
}
