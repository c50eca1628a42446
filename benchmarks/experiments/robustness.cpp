// The robustness matrix (issue 9): every path under every scenario for each frontend, with the
// capabilities beyond the paper switched on one after the other. Scenarios and variants are
// config files in configs/robustness: a scenario is a frozen repeat config, a variant an overlay
// merged over it, and variant k carries the overlays of variants 0..k. A variant whose overlay
// this build does not accept (a key of a capability not merged yet) is reported and skipped.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include "bearnav/cli_args.hpp"
#include "bearnav/engine.hpp"
#include "bearnav/evaluation.hpp"
#include "bearnav/file_io.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/plot.hpp"
#include "sim_setup.hpp"

#ifndef BEARNAV_ROBUSTNESS_CONFIGS
#define BEARNAV_ROBUSTNESS_CONFIGS "configs/robustness"
#endif

namespace bearnav::experiments {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kPaths = {"oval", "lemniscate", "square"};
const std::vector<std::string> kScenarios = {"day", "noise", "night-day-map", "moved-objects"};
const std::vector<std::string> kVariants = {"paper", "confident", "along-path", "full"};
// The reference every vision variant must beat: the same repeat steered by the profile alone.
const std::string kProfileOnly = "profile-only";

struct Options {
  std::vector<std::string> paths, scenarios, variants;
  std::vector<Frontend> frontends;
  int loops = 10, seeds = 3;
  std::optional<Offset> offset;  // none: each scenario's own start offset
  fs::path out, configs;
};

std::vector<std::string> pick(const std::string& option, const std::optional<std::string>& value,
                              const std::vector<std::string>& known) {
  if (!value || *value == "all") return known;
  std::vector<std::string> chosen;
  std::stringstream words(*value);
  for (std::string word; std::getline(words, word, ',');) {
    if (std::find(known.begin(), known.end(), word) == known.end())
      throw Error("--" + option + ": unknown '" + word + "', expected all or a comma-separated "
                  "list of " + join(known));
    chosen.push_back(word);
  }
  return chosen;
}

bool parse(int argc, char** argv, Options& options) {
  cli::Args args(
      "bearnav experiment robustness [--loops N] [--out DIR] [--path P] [--scenario S] "
      "[--frontend F] [--variant V] [--seeds N] [--offset O] [--configs DIR]",
      "Teaches each path by day and repeats it under each scenario, for each frontend and "
      "variant (cumulative: paper, confident, along-path, full), plus the profile-only repeat "
      "as the reference, over several noise seeds. Writes robustness.csv (loop-end error, the "
      "worst seed), robustness-loops.csv (RMS and max error along each loop, worst seed), "
      "robustness-seeds.csv (every seed), robustness.md and one PNG per path and frontend. "
      "P, S, F and V take all or a comma-separated list.");
  args.option("loops", "N", "repeats of the path", "10")
      .option("out", "DIR", "output folder", "bearnav-robustness")
      .option("path", "P", "oval, lemniscate, square", "all")
      .option("scenario", "S", "day, noise, night-day-map, moved-objects", "all")
      .option("frontend", "F", "orb, agast+brief, surf", "all")
      .option("variant", "V", "paper, confident, along-path, full", "all")
      .option("seeds", "N", "noise seeds per run, from the scenario's noise_seed on", "3")
      .option("offset", "O",
              "start offset of every repeat: 1m (sideways), 0.9m+0.8m (behind and sideways), or "
              "scenario (each scenario config's own)",
              "scenario")
      .option("configs", "DIR", "scenario and variant configs", BEARNAV_ROBUSTNESS_CONFIGS);
  if (!args.parse(argc, argv)) return false;
  options.loops = args.get_int("loops");
  options.seeds = args.get_int("seeds");
  if (options.loops < 1) throw Error("--loops: expected an integer >= 1");
  if (options.seeds < 1) throw Error("--seeds: expected an integer >= 1");
  options.paths = pick("path", args.get_optional("path"), kPaths);
  options.scenarios = pick("scenario", args.get_optional("scenario"), kScenarios);
  options.variants = pick("variant", args.get_optional("variant"), kVariants);
  std::vector<std::string> frontend_names;
  for (const Frontend& f : shipped_frontends()) frontend_names.push_back(f.name);
  for (const std::string& name : pick("frontend", args.get_optional("frontend"), frontend_names))
    for (const Frontend& f : shipped_frontends())
      if (f.name == name) options.frontends.push_back(f);
  if (const auto offset = args.get_optional("offset"); offset && *offset != "scenario") {
    std::vector<std::string> names;
    for (const Offset& o : paper_offsets()) {
      if (o.name == *offset) options.offset = o;
      names.push_back(o.name);
    }
    if (!options.offset)
      throw Error("--offset: expected scenario or one of " + join(names) + ", got '" + *offset +
                  "'");
  }
  options.out = args.get("out");
  options.configs = args.get("configs");
  return true;
}

// One repeat's errors: at each loop end ([0]: the start) and along each loop (RMS and max against
// the taught pose at the same distance, [k-1]: loop k).
struct RunErrors {
  std::vector<double> loop_end, rms, max;
  std::vector<PositionError> loop_end_parts;  // the loop-end errors along and across the path
};

RunErrors errors_of(const Map& map, const ClosedLoopRecord& record, int loops) {
  RunErrors e;
  for (const PositionError& p : record.loop_errors) e.loop_end.push_back(p.total());
  e.loop_end_parts = record.loop_errors;
  std::vector<double> squares(loops, 0.0), worst(loops, 0.0);
  std::vector<int> samples(loops, 0);
  for (const TelemetryRecord& step : record.steps) {
    if (!step.ground_truth || step.traversal >= loops) continue;
    const std::optional<Pose2D> taught = taught_pose_at(map, step.distance);
    if (!taught) continue;
    const double error = position_error(*taught, *step.ground_truth).total();
    squares[step.traversal] += error * error;
    worst[step.traversal] = std::max(worst[step.traversal], error);
    ++samples[step.traversal];
  }
  for (int k = 0; k < loops; ++k) {
    e.rms.push_back(samples[k] ? std::sqrt(squares[k] / samples[k]) : NAN);
    e.max.push_back(samples[k] ? worst[k] : NAN);
  }
  return e;
}

// The worst of the seeds, loop by loop; a run that stalled has fewer loop ends and counts as
// failed (infinite error) for the loops it did not reach.
std::vector<double> worst_of(const std::vector<RunErrors>& runs,
                             std::vector<double> RunErrors::*field, size_t size) {
  std::vector<double> worst(size, 0.0);
  for (const RunErrors& run : runs)
    for (size_t k = 0; k < size; ++k)
      worst[k] = std::max(worst[k], k < (run.*field).size() && !std::isnan((run.*field)[k])
                                        ? (run.*field)[k]
                                        : INFINITY);
  return worst;
}

std::string metres(double value) {
  if (std::isinf(value)) return "fail";
  std::ostringstream text;
  text << std::fixed << std::setprecision(3) << value;
  return text.str();
}

struct Cell {
  std::string scenario, path, frontend, variant;
  std::vector<RunErrors> seeds;
  std::string skipped;  // why the variant did not run, if it did not
};

class Robustness {
 public:
  explicit Robustness(Options options)
      : options_(std::move(options)), registry_(make_registry(Config::builtin_default())) {
    fs::create_directories(options_.out / "maps");
  }

  void run_all() {
    for (const std::string& path : options_.paths)
      for (const Frontend& frontend : options_.frontends)
        for (const std::string& scenario : options_.scenarios) {
          cells_.push_back(run_cell(scenario, path, frontend, kProfileOnly));
          for (const std::string& variant : options_.variants)
            cells_.push_back(run_cell(scenario, path, frontend, variant));
        }
    write_outputs();
  }

 private:
  nlohmann::json config_file(const std::string& name) const {
    return read_json_file(options_.configs / (name + ".json"), "robustness config", true);
  }

  nlohmann::json on_path(nlohmann::json config, const std::string& path,
                         const Frontend& frontend) const {
    config["feature"] = frontend.feature;
    nlohmann::json& params = config["robot"]["params"];
    params["path"] = path;
    params["world"].merge_patch(world_of(path));
    return config;
  }

  const Map& map_for(const Frontend& frontend, const std::string& path) {
    const std::string key = path + "-" + frontend.name;
    auto found = maps_.find(key);
    if (found != maps_.end()) return found->second;
    std::string folder = key;
    std::replace(folder.begin(), folder.end(), '+', '_');
    const fs::path dir = options_.out / "maps" / folder;
    fs::remove_all(dir);
    const Config teach = Config::from_json(on_path(config_file("teach"), path, frontend),
                                           (options_.configs / "teach.json").string());
    teach_from_config(teach, registry_, dir);
    return maps_.emplace(key, Map::load(dir)).first->second;
  }

  // The scenario's repeat with the variant's overlays (and those of the variants before it).
  Config repeat_config(const std::string& scenario, const std::string& path,
                       const Frontend& frontend, const std::string& variant, int seed) const {
    nlohmann::json config = on_path(config_file(scenario), path, frontend);
    std::string origin = (options_.configs / (scenario + ".json")).string();
    if (variant != kProfileOnly)
      for (const std::string& v : kVariants) {
        config.merge_patch(config_file("variant-" + v));
        origin += " + variant-" + v + ".json";
        if (v == variant) break;
      }
    nlohmann::json& params = config["robot"]["params"];
    params["noise_seed"] = params.value("noise_seed", 1) + seed;
    if (options_.offset)
      params["start_offset"] = {
          {"x", options_.offset->x}, {"y", options_.offset->y}, {"theta", 0.0}};
    return Config::from_json(config, origin);
  }

  Cell run_cell(const std::string& scenario, const std::string& path, const Frontend& frontend,
                const std::string& variant) {
    Cell cell{scenario, path, frontend.name, variant, {}, ""};
    std::cout << scenario << ", " << path << ", " << frontend.name << ", " << variant << ":"
              << std::flush;
    for (int seed = 0; seed < options_.seeds; ++seed) {
      std::optional<Config> config;
      try {
        config = repeat_config(scenario, path, frontend, variant, seed);
      } catch (const Error& e) {
        cell.skipped = e.what();
        std::cout << " not run, this build rejects its config: " << cell.skipped << std::endl;
        return cell;
      }
      const Map& taught = map_for(frontend, path);
      RepeatSettings settings = repeat_settings(*config);
      // A repeat that learns writes into its map: each gets a fresh copy, so that no seed or
      // variant repeats a map another one taught.
      std::optional<Map> own;
      if (settings.learning.enabled) {
        const fs::path copy = taught.directory().string() + "-" + scenario + "-" + variant +
                              "-seed" + std::to_string(seed);
        fs::remove_all(copy);
        fs::copy(taught.directory(), copy, fs::copy_options::recursive);
        own = Map::load(copy);
      }
      const Map& map = own ? *own : taught;
      settings.traversals = options_.loops;
      if (variant == kProfileOnly) settings.mode = RepeatMode::ProfileOnly;
      const ClosedLoopRecord record = repeat_and_evaluate(*config, registry_, map, settings);
      cell.seeds.push_back(errors_of(map, record, options_.loops));
      std::cout << " [seed " << seed << "] " << metres(cell.seeds.back().loop_end.back())
                << (record.result.stalled ? " (stalled)" : "") << std::flush;
    }
    std::cout << "  (loop-end error of the last loop [m])" << std::endl;
    return cell;
  }

  const Cell* profile_only_of(const Cell& cell) const {
    for (const Cell& c : cells_)
      if (c.variant == kProfileOnly && c.scenario == cell.scenario && c.path == cell.path &&
          c.frontend == cell.frontend)
        return &c;
    return nullptr;
  }

  // Loop ends (1..loops, all seeds) where the run is below the profile-only run of its seed.
  std::string below_profile(const Cell& cell) const {
    const Cell* reference = profile_only_of(cell);
    if (!reference || cell.variant == kProfileOnly) return "";
    int below = 0, total = 0;
    for (size_t s = 0; s < cell.seeds.size(); ++s)
      for (int k = 1; k <= options_.loops; ++k) {
        ++total;
        const auto& mine = cell.seeds[s].loop_end;
        const auto& theirs = reference->seeds[s].loop_end;
        below += k < static_cast<int>(mine.size()) &&
                 (k >= static_cast<int>(theirs.size()) || mine[k] < theirs[k]);
      }
    return std::to_string(below) + "/" + std::to_string(total);
  }

  void write_outputs() const {
    const size_t ends = options_.loops + 1;
    std::ofstream csv(options_.out / "robustness.csv");
    std::ofstream loops_csv(options_.out / "robustness-loops.csv");
    std::ofstream seeds_csv(options_.out / "robustness-seeds.csv");
    csv << "scenario,path,frontend,variant,loop,error_m\n";
    loops_csv << "scenario,path,frontend,variant,loop,rms_m,max_m\n";
    seeds_csv << "scenario,path,frontend,variant,seed,loop,error_m,rms_m,max_m,longitudinal_m,"
                 "lateral_m\n";
    std::ostringstream md;
    if (options_.offset)
      md << "Every repeat started " << options_.offset->name << " off the path's start (x "
         << options_.offset->x << " m, y " << options_.offset->y << " m).\n\n";
    md << "Loop-end position error [m], the worst of " << options_.seeds
       << " noise seeds (loop 0: the start of the repeat); RMS and max: along each loop, against "
          "the taught pose at the same distance, worst loop and seed; below profile-only: loop "
          "ends (all seeds) where the run's error is below the profile-only repeat's of the same "
          "seed.\n\n| scenario | path | frontend | variant | loop ends 0..." << options_.loops
       << " | max from loop 3 | max RMS | max | below profile-only |\n|---|---|---|---|---|---:|---:|---:|---:|\n";
    for (const Cell& cell : cells_) {
      const std::string key =
          cell.scenario + "," + cell.path + "," + cell.frontend + "," + cell.variant + ",";
      md << "| " << cell.scenario << " | " << cell.path << " | " << cell.frontend << " | "
         << cell.variant << " | ";
      if (!cell.skipped.empty()) {
        // The origin lists every file merged; the pointer and the problem say what is missing.
        const size_t problem = cell.skipped.rfind(".json: ");
        md << "not run: "
           << (problem == std::string::npos ? cell.skipped : cell.skipped.substr(problem + 7))
           << " | | | | |\n";
        continue;
      }
      const std::vector<double> end = worst_of(cell.seeds, &RunErrors::loop_end, ends);
      const std::vector<double> rms = worst_of(cell.seeds, &RunErrors::rms, options_.loops);
      const std::vector<double> max = worst_of(cell.seeds, &RunErrors::max, options_.loops);
      for (size_t k = 0; k < ends; ++k) csv << key << k << ',' << metres(end[k]) << '\n';
      for (int k = 0; k < options_.loops; ++k)
        loops_csv << key << k + 1 << ',' << metres(rms[k]) << ',' << metres(max[k]) << '\n';
      for (size_t s = 0; s < cell.seeds.size(); ++s) {
        const RunErrors& run = cell.seeds[s];
        for (size_t k = 0; k < ends; ++k)
          seeds_csv << key << s << ',' << k << ','
                    << (k < run.loop_end.size() ? metres(run.loop_end[k]) : "fail") << ','
                    << (k > 0 ? metres(run.rms[k - 1]) : "") << ','
                    << (k > 0 ? metres(run.max[k - 1]) : "") << ','
                    << (k < run.loop_end_parts.size() ? metres(run.loop_end_parts[k].longitudinal)
                                                      : "fail")
                    << ','
                    << (k < run.loop_end_parts.size() ? metres(run.loop_end_parts[k].lateral)
                                                      : "fail")
                    << '\n';
      }
      std::ostringstream list;
      for (size_t k = 0; k < ends; ++k) list << (k ? " " : "") << std::setprecision(2) << std::fixed << end[k];
      md << list.str() << " | "
         << (ends > 3 ? metres(*std::max_element(end.begin() + 3, end.end())) : "") << " | "
         << metres(*std::max_element(rms.begin(), rms.end())) << " | "
         << metres(*std::max_element(max.begin(), max.end())) << " | " << below_profile(cell)
         << " |\n";
    }
    write_file_atomically(options_.out / "robustness.md", md.str());
    write_plots();
    std::cout << md.str() << "\nwritten: " << (options_.out / "robustness.csv").string() << ", "
              << (options_.out / "robustness.md").string() << std::endl;
  }

  // Per path and frontend: the loop-end error (worst seed) of each scenario and variant, a colour
  // per scenario and a style per variant. The profile-only runs of scenarios that change only
  // what the camera sees are the same run; it is drawn once.
  void write_plots() const {
    const std::vector<cv::Scalar> scenario_colours = {
        {180, 119, 31}, {14, 127, 255}, {40, 39, 214}, {44, 160, 44}};
    const std::vector<plot::Style> variant_styles = {plot::Style::Line, plot::Style::LinePoints,
                                                     plot::Style::Points, plot::Style::Step};
    auto index_of = [](const std::vector<std::string>& names, const std::string& name) {
      return static_cast<size_t>(std::find(names.begin(), names.end(), name) - names.begin());
    };
    for (const std::string& path : options_.paths)
      for (const Frontend& frontend : options_.frontends) {
        std::vector<plot::Series> series;
        for (const Cell& cell : cells_) {
          if (cell.path != path || cell.frontend != frontend.name || !cell.skipped.empty())
            continue;
          plot::Series s;
          const auto end = worst_of(cell.seeds, &RunErrors::loop_end, options_.loops + 1);
          for (size_t k = 0; k < end.size(); ++k)
            if (std::isfinite(end[k])) {
              s.x.push_back(static_cast<double>(k));
              s.y.push_back(end[k]);
            }
          if (cell.variant == kProfileOnly) {
            const bool drawn = std::any_of(series.begin(), series.end(), [&](const plot::Series& o) {
              return o.label.rfind(kProfileOnly, 0) == 0 && o.y == s.y;
            });
            if (drawn) continue;
            s.label = kProfileOnly + " (" + cell.scenario + ")";
            s.color = cv::Scalar(128, 128, 128);
          } else {
            s.label = cell.scenario + ", " + cell.variant;
            s.color = scenario_colours[index_of(kScenarios, cell.scenario) % 4];
            s.style = variant_styles[index_of(kVariants, cell.variant) % 4];
          }
          series.push_back(std::move(s));
        }
        if (series.empty()) continue;
        plot::Axes axes;
        axes.title = "Robustness: loop-end error, worst of " + std::to_string(options_.seeds) +
                     " seeds, " + path + ", " + frontend.name;
        axes.x_label = "loop (0: start of the repeat)";
        axes.y_label = "position error [m]";
        axes.y_min = 0.0;
        std::string name = "robustness-" + path + "-" + frontend.name + ".png";
        std::replace(name.begin(), name.end(), '+', '_');
        write_image_atomically(options_.out / name, plot::xy_chart(axes, series, {1000, 650}));
      }
  }

  Options options_;
  PluginRegistry registry_;
  std::map<std::string, Map> maps_;
  std::vector<Cell> cells_;
};

}  // namespace

int robustness_main(int argc, char** argv) {
  Options options;
  if (!parse(argc, argv, options)) return 0;
  Robustness(std::move(options)).run_all();
  return 0;
}

}  // namespace bearnav::experiments
