// How long a map takes to open and how much memory holding it costs, by the route's length.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>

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

// The kernel's peak resident set of this process (file-backed pages included), in MB.
double peak_rss_mb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  throw std::runtime_error("/proc/self/status has no VmHWM line");
}

// CPU time of this process (all threads): on a shared machine the wall time of an open includes
// waiting for a core, which this does not.
double cpu_seconds() {
  timespec now{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
  return double(now.tv_sec) + double(now.tv_nsec) * 1e-9;
}

struct Measurement {
  double open_s = 0.0;
  double open_cpu_s = 0.0;
  double peak_mb = 0.0;
  double worst_wait_ms = 0.0;  // replay only: the longest local_map() call
  std::size_t misses = 0;      // replay only: lookups the prefetch thread had not read yet
  std::size_t lookups = 0;
  std::size_t features = 0;
};

struct ReplayPace {
  double step_m = 0.2;    // travelled per control step
  double step_ms = 1.0;   // how long a step lasts
};

// What a repeat does to the map at each step (framework/src/engine/repeat.cpp): ask for the local
// maps from the nearest one on to be read ahead, then take the nearest, and spend the rest of
// the step on the image. The wait is that of local_map() alone, what a step would stall on.
Measurement replay(const bearnav::Map& map, Measurement measurement, const ReplayPace& pace) {
  const auto step = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double, std::milli>(pace.step_ms));
  auto step_start = Clock::now();
  for (double distance = 0.0; distance <= map.length(); distance += pace.step_m) {
    const std::size_t index = map.nearest_local_map(distance);
    (void)map.profile_at(distance);
    map.prefetch(distance);
    if (!map.in_memory(index)) ++measurement.misses;
    const auto asked = Clock::now();
    const auto local_map = map.local_map(index);
    measurement.worst_wait_ms = std::max(measurement.worst_wait_ms, seconds_since(asked) * 1e3);
    measurement.features += local_map->features.keypoints.size();
    ++measurement.lookups;
    step_start += step;
    std::this_thread::sleep_until(step_start);
  }
  return measurement;
}

// One measurement in this (fresh) process: `how` is load, open or replay.
Measurement measure(const fs::path& dir, const std::string& how, const ReplayPace& pace) {
  Measurement measurement;
  const double cpu_start = cpu_seconds();
  const auto start = Clock::now();
  if (how == "load") {
    const bearnav::Map map = bearnav::Map::load(dir);
    measurement.open_s = seconds_since(start);
    measurement.open_cpu_s = cpu_seconds() - cpu_start;
    for (const auto& local_map : map.local_maps())
      measurement.features += local_map.features.keypoints.size();
  } else if (how == "open" || how == "replay") {
    const bearnav::Map map = bearnav::Map::open(dir);
    measurement.open_s = seconds_since(start);
    measurement.open_cpu_s = cpu_seconds() - cpu_start;
    if (how == "replay") measurement = replay(map, measurement, pace);
  } else {
    throw bearnav::Error("--measure: expected load, open or replay, got '" + how + "'");
  }
  measurement.peak_mb = peak_rss_mb();
  return measurement;
}

// Each measurement in a fresh process, as `bearnav repeat` opens its map: in this process the
// heap and the peak resident set already hold what earlier measurements touched.
Measurement measure_in_fresh_process(const fs::path& dir, const std::string& how,
                                     const ReplayPace& pace) {
  const std::string command = "'" + fs::read_symlink("/proc/self/exe").string() +
                              "' --measure " + how + " --map '" + dir.string() + "' --step-m " +
                              std::to_string(pace.step_m) + " --step-ms " +
                              std::to_string(pace.step_ms);
  FILE* child = ::popen(command.c_str(), "r");
  Measurement m;
  if (!child ||
      std::fscanf(child, "%lf %lf %lf %lf %zu %zu %zu", &m.open_s, &m.open_cpu_s, &m.peak_mb,
                  &m.worst_wait_ms, &m.misses, &m.lookups, &m.features) != 7 ||
      ::pclose(child) != 0)
    throw std::runtime_error("the measurement in a fresh process failed: " + command);
  return m;
}

// The positive integer option `name`.
int count_option(const bearnav::cli::Args& args, const std::string& name) {
  const int value = args.get_int(name);
  if (value < 1) throw bearnav::Error("--" + name + ": expected an integer >= 1, got '" +
                                      args.get(name) + "'");
  return value;
}

void write_map(const fs::path& dir, int maps, int features) {
  bearnav::MapManifest manifest;
  manifest.frontend = "orb";
  manifest.detector = {{"name", "orb"}, {"params", nlohmann::json::object()}};
  manifest.descriptor = manifest.detector;
  manifest.descriptor_info = {cv::NORM_HAMMING, CV_8U, 32};
  manifest.camera = {1024, 384, 1.0};
  manifest.robot = {{"name", "benchmark"}};
  bearnav::SplitMix64 random(42);
  bearnav::MapWriter writer(dir, manifest, {false});
  writer.add_profile_entry({0.0, 0.5, 0.0});
  for (int i = 0; i < maps; ++i) {
    writer.add_local_map(random_local_map(0.2 * i, features, random));
    if (i % 1000 == 999) writer.commit(0.2 * (i + 1));  // the writer's buffer stays small
  }
  writer.finish(0.2 * maps);
}

int run(int argc, char** argv) {
  bearnav::cli::Args args(
      "bearnav map-bench [--features N] [--dir DIR] [--full-load-up-to KM]",
      "Writes random maps of 0.1, 1 and 10 km (local maps 0.2 m apart) into DIR and prints, each "
      "measured in a fresh process, the time to open a map as a repeat does and the peak resident "
      "set (VmHWM), the same for a full load that checks every record (what `bearnav map info` "
      "does), and for 10 km a replay of the lookups a 10 km repeat makes; then deletes them.");
  args.option("features", "N", "features per local map", "500")
      .option("dir", "DIR", "where the maps are written (default: bearnav-map-bench in the "
              "temporary folder)")
      .option("full-load-up-to", "KM", "time full loads only of maps up to this long", "1")
      .option("measure", "HOW", "load, open or replay the map in --map once and print open s, "
              "open CPU s, peak MB, worst local_map() wait ms, misses, lookups and features (what the fresh processes run)")
      .option("map", "DIR", "the map --measure reads")
      .flag("keep", "leave the maps in DIR (to run `bearnav map info` or --measure on them)")
      .option("step-m", "M", "replay: metres travelled per step (2 m/s at 10 Hz: a local map "
              "per step)", "0.2")
      .option("step-ms", "MS", "replay: how long a step lasts (a repeat's is 100 ms; shorter "
              "makes the replay quicker and the prefetching harder)", "1");
  if (!args.parse(argc, argv)) return 0;
  ReplayPace pace;
  pace.step_m = args.get_number("step-m");
  pace.step_ms = args.get_number("step-ms");
  if (!(pace.step_m > 0.0) || !(pace.step_ms >= 0.0))
    throw bearnav::Error("--step-m must be positive and --step-ms not negative");
  if (const auto how = args.get_optional("measure")) {
    const Measurement m = measure(args.get("map"), *how, pace);
    std::printf("%.6f %.6f %.3f %.6f %zu %zu %zu\n", m.open_s, m.open_cpu_s, m.peak_mb,
                m.worst_wait_ms, m.misses, m.lookups, m.features);
    return 0;
  }
  const int features = count_option(args, "features");
  const double full_load_km = std::stod(args.get("full-load-up-to"));
  const fs::path root =
      args.get_optional("dir").value_or((fs::temp_directory_path() / "bearnav-map-bench").string());
  fs::remove_all(root);
  std::cout << std::fixed << std::setprecision(3) << features
            << " features per local map, 0.2 m apart; each figure from a fresh process, page "
               "cache warm\n";
  for (const double km : {0.1, 1.0, 10.0}) {
    const int maps = int(std::lround(km * 1000.0 / 0.2));
    const fs::path dir = root / (std::to_string(maps) + "-local-maps");
    const auto write_start = Clock::now();
    write_map(dir, maps, features);
    const double write_s = seconds_since(write_start);
    std::uintmax_t bytes = 0;
    for (const auto& entry : fs::directory_iterator(dir)) bytes += entry.file_size();
    std::cout << km << " km: " << maps << " local maps, " << bytes / 1e6
              << " MB on disk, written in " << write_s << " s\n";
    const Measurement open = measure_in_fresh_process(dir, "open", pace);
    std::cout << "  open (repeat):        " << open.open_s * 1e3 << " ms (CPU "
              << open.open_cpu_s * 1e3 << " ms), peak RSS " << open.peak_mb << " MB\n";
    if (km <= full_load_km) {
      const Measurement load = measure_in_fresh_process(dir, "load", pace);
      std::cout << "  load (all checked):   " << load.open_s * 1e3 << " ms (CPU "
                << load.open_cpu_s * 1e3 << " ms), peak RSS " << load.peak_mb << " MB\n";
    }
    if (km == 10.0) {
      const Measurement replayed = measure_in_fresh_process(dir, "replay", pace);
      std::cout << "  replay of a repeat:   " << replayed.lookups << " steps of " << pace.step_m
                << " m, " << pace.step_ms << " ms each: worst local_map() wait "
                << replayed.worst_wait_ms << " ms, " << replayed.misses
                << " lookups not prefetched, peak RSS " << replayed.peak_mb << " MB ("
                << replayed.features << " features handed out)\n";
    }
    if (!args.flag_set("keep")) fs::remove_all(dir);
  }
  if (!args.flag_set("keep")) fs::remove_all(root);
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
