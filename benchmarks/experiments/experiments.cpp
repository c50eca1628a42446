// The paper's closed-loop experiments (Krajnik et al., section "Experiments") on the simulated
// robot: the robot is taught a path, displaced from its start and left to repeat the path many
// times; the ground-truth position error at the path start is recorded after every loop.
//   1 "profile":  the path profile alone: the error is not corrected and grows with the drift;
//   2 "vision":   constant speed and visual heading correction alone: fails on sharp turns;
//   3 "combined": profile + vision: the error shrinks and stays small.
//   "model":      the error decay on curved segments against the model's rate v/(2l), and the
//                 straight segments, where only the lateral error shrinks.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "bearnav/cli_args.hpp"
#include "bearnav/engine.hpp"
#include "bearnav/evaluation.hpp"
#include "bearnav/image_io.hpp"
#include "sim_setup.hpp"

namespace {

namespace fs = std::filesystem;
using namespace bearnav;
using experiments::Frontend;
using experiments::Offset;
using experiments::paper_offsets;
using experiments::world_of;

struct Options {
  std::vector<std::string> experiments;
  std::vector<Frontend> frontends;
  int loops = 0;
  fs::path out;
  std::string path;  // only this path, when set
  std::string localiser;  // the localiser plugin of the repeats; empty: the config's default
};

const std::vector<std::string> kExperiments = {"profile", "vision", "combined", "model"};

// Returns false after printing the help.
bool parse(int argc, char** argv, Options& options) {
  cli::Args args(
      "bearnav experiment [profile|vision|combined|model|all ...] [--frontend NAME|all] "
      "[--loops N] [--path oval|lemniscate|square] [--out DIR]\n"
      "       bearnav experiment robustness --help",
      "Runs the paper's closed-loop experiments on the simulated robot and writes a CSV and a PNG "
      "plot per run into the output folder. Vision-only runs stop at 3 loops. The lemniscate's "
      "world has its landmarks 4-12 m from the path, the others 2-8 m.");
  args.positional_list("experiments", "profile, vision, combined, model or all (default: all)")
      .option("frontend", "NAME", "orb, agast+brief, surf or all", "orb")
      .option("loops", "N", "repeats of the path (the paper's count)", "20")
      .option("path", "NAME", "only this path: oval, lemniscate or square")
      .option("localiser", "NAME", "the repeats' localiser: odometry (the paper's), visual, or "
              "{\"name\": ..., \"params\": {...}} (default: the built-in config's)")
      .option("out", "DIR", "output folder", "bearnav-experiments");
  if (!args.parse(argc, argv)) return false;
  for (const std::string& word : args.list("experiments")) {
    if (word == "all")
      options.experiments = kExperiments;
    else if (std::find(kExperiments.begin(), kExperiments.end(), word) != kExperiments.end())
      options.experiments.push_back(word);
    else
      throw Error("unknown experiment '" + word +
                  "': expected profile, vision, combined, model or all (see --help)");
  }
  if (options.experiments.empty()) options.experiments = kExperiments;
  options.loops = args.get_int("loops");
  if (options.loops < 1) throw Error("--loops: expected an integer >= 1");
  options.path = args.get_optional("path").value_or("");
  options.localiser = args.get_optional("localiser").value_or("");
  options.out = args.get("out");
  const std::string frontend = args.get("frontend");
  for (const Frontend& known : experiments::shipped_frontends())
    if (frontend == "all" || frontend == known.name) options.frontends.push_back(known);
  if (options.frontends.empty())
    throw Error("--frontend: expected orb, agast+brief, surf or all, got '" + frontend + "'");
  return true;
}

nlohmann::json robot_params(const std::string& path, const nlohmann::json& extra) {
  nlohmann::json params = extra;
  params["path"] = path;
  params["world"] = world_of(path);
  return params;
}

// The teach run: the operator drives the ideal path (no random slip; odometry still drifts).
Config teach_config(const Frontend& frontend, const std::string& path) {
  return Config::from_json(
      {{"feature", frontend.feature},
       {"robot", {{"name", "sim"}, {"params", robot_params(path, {{"odometry", {{"slip_noise", 0.0}}}})}}},
       {"map", {{"fsync", false}}}},
      "experiment teach (" + path + ")");
}

// A repeat run: displaced, with its own noise seed, full random wheel slip and more systematic slip
// than the teach (5 % instead of 2 %), as on another day: the odometry no longer matches the
// profile, which is what makes the profile alone drift.
Config repeat_config(const Frontend& frontend, const std::string& path, const Offset& offset,
                     const std::string& localiser) {
  nlohmann::json config = {{"feature", frontend.feature},
       {"robot",
        {{"name", "sim"},
         {"params", robot_params(path, {{"noise_seed", 2},
                                        {"odometry", {{"slip", 0.05}}},
                                        {"start_offset", {{"x", offset.x}, {"y", offset.y}}}})}}}};
  if (!localiser.empty())
    config["localiser"] =
        localiser.front() == '{' ? nlohmann::json::parse(localiser) : nlohmann::json(localiser);
  return Config::from_json(config, "experiment repeat (" + path + ")");
}

struct RunKey {
  std::string experiment, path, frontend, offset;
  std::string file_stem() const {
    std::string stem = experiment + "-" + path + "-" + frontend + "-" + offset;
    std::replace(stem.begin(), stem.end(), '+', '_');
    return stem;
  }
};

class Experiments {
 public:
  explicit Experiments(Options options)
      : options_(std::move(options)),
        registry_(make_registry(Config::builtin_default())),
        summary_(prepare(options_.out) / "summary.csv") {
    summary_ << "experiment,path,frontend,offset,mode,loop,longitudinal_m,lateral_m,error_m\n";
  }

  void run_all() {
    for (const Frontend& frontend : options_.frontends) {
      if (!available(frontend)) continue;
      for (const std::string& experiment : options_.experiments) {
        if (experiment == "profile") closed_loop(frontend, "profile", RepeatMode::ProfileOnly, {"oval", "lemniscate"}, options_.loops);
        if (experiment == "vision") closed_loop(frontend, "vision", RepeatMode::VisionOnly, {"square", "oval"}, std::min(options_.loops, 3));
        if (experiment == "combined") closed_loop(frontend, "combined", RepeatMode::ProfileAndVision, {"oval", "lemniscate", "square"}, options_.loops);
        if (experiment == "model")
          for (const std::string path : {"oval", "lemniscate"})
            if (options_.path.empty() || options_.path == path) model(frontend, path);
      }
    }
    std::cout << "summary: " << (options_.out / "summary.csv").string() << "\n";
  }

 private:
  static const fs::path& prepare(const fs::path& dir) {
    fs::create_directories(dir / "maps");
    return dir;
  }

  bool available(const Frontend& frontend) const {
    try {
      make_pipeline(teach_config(frontend, "oval"), registry_);
      return true;
    } catch (const Error& e) {
      std::cout << "skipping frontend " << frontend.name << ": " << e.what() << "\n";
      return false;
    }
  }

  const Map& map_for(const Frontend& frontend, const std::string& path) {
    const std::string key = frontend.name + "/" + path;
    auto found = maps_.find(key);
    if (found != maps_.end()) return found->second;
    std::string folder = path + "-" + frontend.name;
    std::replace(folder.begin(), folder.end(), '+', '_');
    const fs::path dir = options_.out / "maps" / folder;
    fs::remove_all(dir);
    teach_from_config(teach_config(frontend, path), registry_, dir);
    return maps_.emplace(key, Map::load(dir)).first->second;
  }

  ClosedLoopRecord run(const RunKey& key, const Frontend& frontend, const Offset& offset,
                       RepeatMode mode, int loops) {
    const Map& map = map_for(frontend, key.path);
    const Config config = repeat_config(frontend, key.path, offset, options_.localiser);
    RepeatSettings settings = repeat_settings(config);
    settings.mode = mode;
    settings.traversals = loops;
    const auto started = std::chrono::steady_clock::now();
    ClosedLoopRecord record = repeat_and_evaluate(config, registry_, map, settings);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

    const fs::path stem = options_.out / key.file_stem();
    write_loop_errors_csv(stem.string() + ".csv", record);
    write_image_atomically(stem.string() + ".png",
                           plot_closed_loop(map, record,
                                            key.experiment + " " + to_string(mode) + ", " +
                                                key.path + ", " + key.frontend + ", start " +
                                                key.offset));
    std::cout << std::fixed << std::setprecision(3) << key.experiment << " (" << to_string(mode)
              << ") " << key.path << " [" << map.length() << " m], " << key.frontend
              << ", start offset " << key.offset << ":";
    for (std::size_t loop = 0; loop < record.loop_errors.size(); ++loop) {
      const PositionError& e = record.loop_errors[loop];
      std::cout << (loop % 10 == 0 ? "\n   " : "") << " " << e.total();
      summary_ << key.experiment << ',' << key.path << ',' << key.frontend << ',' << key.offset
               << ',' << to_string(mode) << ',' << loop << ',' << e.longitudinal << ','
               << e.lateral << ',' << e.total() << '\n';
    }
    if (record.result.stalled) std::cout << "\n    (stalled)";
    std::cout << std::setprecision(1) << "\n    error [m] at the start, then after each loop; "
              << seconds << " s; " << stem.string() << ".png" << std::endl;
    return record;
  }

  void closed_loop(const Frontend& frontend, const std::string& experiment, RepeatMode mode,
                   const std::vector<std::string>& paths, int loops) {
    for (const std::string& path : paths)
      for (const Offset& offset : paper_offsets())
        if (options_.path.empty() || options_.path == path)
          run({experiment, path, frontend.name, offset.name}, frontend, offset, mode, loops);
  }

  // Fits ln|e| = a - rate * t over the first loop's curved segments (time counted on them only)
  // and compares the rate with v/(2l) for l between the nearest and farthest objects of the
  // simulated world. On the straight segments it reports how the lateral and the longitudinal
  // errors change from the segment's start to its end.
  void model(const Frontend& frontend, const std::string& path) {
    const Offset& offset = paper_offsets().front();
    const RunKey key{"model", path, frontend.name, offset.name};
    const ClosedLoopRecord record = run(key, frontend, offset, RepeatMode::ProfileAndVision, 1);
    const Map& map = map_for(frontend, path);
    const auto errors = first_loop_errors(map, record);

    double curved_time = 0.0, previous_distance = 0.0;
    double sum_t = 0, sum_y = 0, sum_tt = 0, sum_ty = 0;
    int samples = 0;
    double speed = 0.0;
    struct Straight {
      double start_distance;
      PositionError first, last;
    };
    std::vector<Straight> straights;
    bool in_straight = false;
    for (const auto& [distance, error] : errors) {
      const ProfileEntry& profile = map.profile_at(distance);
      const double step_time = std::max(0.0, distance - previous_distance) / profile.linear;
      previous_distance = distance;
      if (std::abs(profile.angular) > 1e-3) {
        in_straight = false;
        curved_time += step_time;
        if (error.total() < 1e-3) continue;
        const double y = std::log(error.total());
        sum_t += curved_time;
        sum_y += y;
        sum_tt += curved_time * curved_time;
        sum_ty += curved_time * y;
        speed += profile.linear;
        ++samples;
      } else {
        if (!in_straight) straights.push_back({distance, error, error});
        straights.back().last = error;
        in_straight = true;
      }
    }
    const double rate = -(samples * sum_ty - sum_t * sum_y) / (samples * sum_tt - sum_t * sum_t);
    speed /= std::max(1, samples);
    nlohmann::json world = registry_.find("sim", PluginKind::Robot).default_params.at("world");
    world.update(world_of(path));
    const double near = world.at("min_distance").get<double>();
    const double far = world.at("max_distance").get<double>();
    std::cout << std::fixed << std::setprecision(3) << "model check (" << frontend.name << ", "
              << path << ", first loop):\n"
              << "  curved segments: measured decay rate of the position error " << rate
              << " 1/s (" << samples << " steps, " << curved_time << " s on curves)\n"
              << "  model: real part of the eigenvalues -v/(2l) with v = " << speed
              << " m/s: rate " << speed / (2 * far) << " .. " << speed / (2 * near)
              << " 1/s for l between the farthest (" << far << " m) and nearest (" << near
              << " m) objects; the measured rate implies l = " << speed / (2 * rate) << " m\n";
    std::ofstream csv(options_.out / (key.file_stem() + "-segments.csv"));
    csv << "segment_start_m,lateral_start_m,lateral_end_m,longitudinal_start_m,longitudinal_end_m\n";
    for (const Straight& s : straights) {
      std::cout << "  straight segment from " << s.start_distance << " m: |lateral| "
                << std::abs(s.first.lateral) << " -> " << std::abs(s.last.lateral)
                << " m, |longitudinal| " << std::abs(s.first.longitudinal) << " -> "
                << std::abs(s.last.longitudinal) << " m" << std::endl;
      csv << s.start_distance << ',' << s.first.lateral << ',' << s.last.lateral << ','
          << s.first.longitudinal << ',' << s.last.longitudinal << '\n';
    }
  }

  Options options_;
  PluginRegistry registry_;
  std::ofstream summary_;
  std::map<std::string, Map> maps_;
};

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc > 1 && std::string(argv[1]) == "robustness")
      return experiments::robustness_main(argc - 1, argv + 1);
    Options options;
    if (!parse(argc, argv, options)) return 0;
    Experiments(std::move(options)).run_all();
    return 0;
  } catch (const Error& e) {
    std::cerr << "bearnav experiment: " << e.what() << "\n";
    return 1;
  }
}
