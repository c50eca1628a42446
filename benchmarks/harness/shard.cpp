#include "shard.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "bearnav/error.hpp"
#include "hash.hpp"
#include "report.hpp"

namespace fs = std::filesystem;

namespace bearnav::bench {
namespace {

constexpr const char* kShardFormat = "bearnav-bench-shard 1";

// Costs measured for the README's table (2 cores, 1024x384 images, 1600 features): extraction
// 3-34 ms per image, brute-force matching about 30 ms per pair, voting negligible.
constexpr double kExtractMicros = 20000.0;          // per 1024x384 image
constexpr double kMatchMicrosAt1600 = 30000.0;      // per pair and pipeline
constexpr double kReferencePixels = 1024.0 * 384.0;
constexpr double kFeaturesWithoutLimit = 500.0;     // a detector without max_features

// The detector's max_features, as the user set it or as the plugin's default.
double expected_features(const PipelineRun& run) {
  const nlohmann::json& detector = run.config.json()["feature"]["detector"];
  const std::string name = detector.is_string() ? detector.get<std::string>()
                                                : detector.value("name", std::string());
  if (detector.is_object() && detector.contains("params") &&
      detector["params"].contains("max_features") && detector["params"]["max_features"].is_number())
    return detector["params"]["max_features"].get<double>();
  const nlohmann::json& defaults = run.registry.find(name, PluginKind::Feature).default_params;
  if (defaults.contains("max_features") && defaults["max_features"].is_number())
    return defaults["max_features"].get<double>();
  return kFeaturesWithoutLimit;
}

using ExtractionKey = std::tuple<int, int, int, int>;  // frontend, dataset, condition or -1, image

std::string read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot read the file");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::uint64_t pixel_hash(const cv::Mat& image) {
  std::uint64_t h = fnv1a(std::to_string(image.cols) + "x" + std::to_string(image.rows) + "/" +
                          std::to_string(image.type()));
  for (int row = 0; row < image.rows; ++row)
    h = fnv1a_append(h, image.ptr(row), image.cols * image.elemSize());
  return h;
}

std::string shard_name(const ShardId& id) {
  return std::to_string(id.index) + "/" + std::to_string(id.count);
}

void copy_into(const fs::path& from, const fs::path& to) {
  std::error_code error;
  fs::create_directories(to.parent_path(), error);
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, error);
  if (error) throw Error(to.string() + ": cannot copy " + from.string() + " (" + error.message() +
                         ")");
}

// One result per line, every number exactly as computed so that a merge reports the same digits.
const char* const kResultsHeader =
    "pipeline,dataset,condition,pair,conclusive,shift_px,error_px,support,matches,map_features,"
    "view_features,detect_ms,describe_ms,match_ms,vote_ms,considered,runner_up";

std::string exact(double value) {
  char text[40];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

std::string results_csv(const std::vector<PairResult>& results) {
  std::ostringstream out;
  out << kResultsHeader << '\n';
  for (const PairResult& r : results)
    out << r.pipeline << ',' << r.dataset << ',' << r.condition << ',' << r.pair << ','
        << (r.conclusive ? 1 : 0) << ',' << exact(r.shift_px) << ',' << exact(r.error_px) << ','
        << r.support << ',' << r.matches << ',' << r.map_features << ',' << r.view_features << ','
        << exact(r.detect_ms) << ',' << exact(r.describe_ms) << ',' << exact(r.match_ms) << ','
        << exact(r.vote_ms) << ',' << r.considered << ',' << r.runner_up << '\n';
  return out.str();
}

std::vector<PairResult> parse_results(const fs::path& file) {
  std::istringstream lines(read_file(file));
  std::string line;
  if (!std::getline(lines, line) || line != kResultsHeader)
    throw Error(file.string() + ": line 1: expected the header " + kResultsHeader);
  std::vector<PairResult> results;
  for (int number = 2; std::getline(lines, line); ++number) {
    std::vector<double> v;
    std::istringstream fields(line);
    bool ok = true;
    for (std::string field; std::getline(fields, field, ',');) {
      char* end = nullptr;
      v.push_back(std::strtod(field.c_str(), &end));
      ok = ok && !field.empty() && *end == '\0';
    }
    if (!ok || v.size() != 17)
      throw Error(file.string() + ": line " + std::to_string(number) +
                  ": expected 17 numbers as in the header");
    PairResult r;
    r.pipeline = static_cast<int>(v[0]), r.dataset = static_cast<int>(v[1]);
    r.condition = static_cast<int>(v[2]), r.pair = static_cast<int>(v[3]);
    r.conclusive = v[4] != 0.0;
    r.shift_px = v[5], r.error_px = v[6];
    r.support = static_cast<int>(v[7]), r.matches = static_cast<int>(v[8]);
    r.map_features = static_cast<int>(v[9]), r.view_features = static_cast<int>(v[10]);
    r.detect_ms = v[11], r.describe_ms = v[12], r.match_ms = v[13], r.vote_ms = v[14];
    r.considered = static_cast<int>(v[15]), r.runner_up = static_cast<int>(v[16]);
    results.push_back(r);
  }
  return results;
}

// A shard folder's record, read and checked for the fields a merge compares.
struct ShardRecord {
  fs::path folder;
  nlohmann::json json;
  ShardId id;
  std::string config_hash;
};

ShardRecord read_record(const fs::path& folder) {
  const fs::path file = folder / "shard.json";
  if (!fs::is_regular_file(file))
    throw Error(folder.string() + ": not a finished shard (no shard.json); expected a folder "
                                  "written by bearnav bench --shard K/N");
  ShardRecord record{folder, {}, {}, {}};
  try {
    record.json = nlohmann::json::parse(read_file(file));
    if (record.json.at("format") != kShardFormat) throw std::runtime_error("format");
    record.id.index = record.json.at("shard").at("index").get<int>();
    record.id.count = record.json.at("shard").at("count").get<int>();
    record.config_hash = record.json.at("config").at("fnv1a64").get<std::string>();
    for (const auto& d : record.json.at("datasets")) {
      d.at("name").get<std::string>();
      d.at("dataset_json_fnv1a64").get<std::string>();
      d.at("pairs_csv_fnv1a64").get<std::string>();
      d.at("images_fnv1a64").get<std::map<std::string, std::string>>();
    }
    record.json.at("results").get<size_t>();
  } catch (const std::exception&) {
    throw Error(file.string() + ": cut short, or not a shard record of this version of bearnav "
                                "bench (expected format \"" + std::string(kShardFormat) + "\")");
  }
  if (record.id.count < 1 || record.id.index < 1 || record.id.index > record.id.count)
    throw Error(file.string() + ": /shard: expected 1 <= index <= count");
  return record;
}

// The first difference between the datasets two shards were made from, or "".
std::string dataset_difference(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.size() != b.size())
    return std::to_string(a.size()) + " datasets against " + std::to_string(b.size());
  for (size_t d = 0; d < a.size(); ++d) {
    const std::string which = "dataset " + std::to_string(d + 1) + " (" +
                              a[d]["name"].get<std::string>() + ")";
    for (const char* field : {"name", "dataset_json_fnv1a64", "pairs_csv_fnv1a64"})
      if (a[d][field] != b[d][field])
        return which + ": " + field + " " + a[d][field].get<std::string>() + " against " +
               b[d][field].get<std::string>();
    const auto& images = b[d]["images_fnv1a64"];
    for (const auto& [path, hash] : a[d]["images_fnv1a64"].items())
      if (images.contains(path) && images[path] != hash)
        return which + ": image " + path + " has other pixels";
  }
  return "";
}

}  // namespace

ShardId parse_shard_id(const std::string& text, const std::string& option) {
  ShardId id;
  char slash = 0;
  std::istringstream in(text);
  if (!(in >> id.index >> slash >> id.count) || slash != '/' || !in.eof() || id.count < 1 ||
      id.index < 1 || id.index > id.count)
    throw Error(option + ": expected K/N with 1 <= K <= N (shard K of N), got '" + text + "'");
  return id;
}

ShardPlan plan_shards(const BenchConfig& bench, const std::vector<Dataset>& datasets, int count) {
  const std::vector<int> frontend_of = frontend_groups(bench);
  const int frontends = frontend_of.empty() ? 0 : *std::max_element(frontend_of.begin(),
                                                                    frontend_of.end()) + 1;
  std::vector<std::int64_t> match_cost(frontends, 0);  // per pair, every pipeline and condition
  for (size_t p = 0; p < bench.pipelines.size(); ++p) {
    const double features = expected_features(bench.pipelines[p]) / 1600.0;
    match_cost[frontend_of[p]] += std::llround(kMatchMicrosAt1600 * features * features) *
                                  static_cast<std::int64_t>(bench.conditions.size());
  }

  ShardPlan plan;
  std::vector<std::vector<ExtractionKey>> keys;
  std::vector<std::int64_t> extract_cost(datasets.size()), own_cost;
  for (size_t d = 0; d < datasets.size(); ++d)
    extract_cost[d] = std::llround(kExtractMicros * datasets[d].image_size.area() /
                                   kReferencePixels);
  for (int f = 0; f < frontends; ++f)
    for (int d = 0; d < static_cast<int>(datasets.size()); ++d) {
      std::map<int, size_t> unit_of_map;
      for (int i = 0; i < static_cast<int>(datasets[d].pairs.size()); ++i) {
        const ImagePair& pair = datasets[d].pairs[i];
        auto [it, inserted] = unit_of_map.emplace(pair.map_image, plan.units.size());
        if (inserted) {
          plan.units.push_back(WorkUnit{f, d, pair.map_image, {}});
          keys.push_back({ExtractionKey{f, d, -1, pair.map_image}});
        }
        plan.units[it->second].pairs.push_back(i);
        for (int c = 0; c < static_cast<int>(bench.conditions.size()); ++c)
          keys[it->second].emplace_back(f, d, bench.conditions[c].synthetic() ? c : -1,
                                        pair.view_image);
      }
    }
  for (size_t u = 0; u < plan.units.size(); ++u) {
    std::sort(keys[u].begin(), keys[u].end());
    keys[u].erase(std::unique(keys[u].begin(), keys[u].end()), keys[u].end());
    const WorkUnit& unit = plan.units[u];
    own_cost.push_back(static_cast<std::int64_t>(keys[u].size()) * extract_cost[unit.dataset] +
                       static_cast<std::int64_t>(unit.pairs.size()) * match_cost[unit.frontend]);
  }

  // Units that share images go next to each other: by frontend, dataset, connected group of
  // images (a place, in the shared sets), then in pairs.csv's order. Each shard then takes a run
  // of consecutive units, cut where its expected cost comes closest to an equal part of what is
  // left, so that few images are extracted by more than one shard.
  std::vector<std::vector<int>> group_of(datasets.size());
  for (size_t d = 0; d < datasets.size(); ++d) {
    std::vector<int> parent(datasets[d].image_paths.size());
    for (size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
    const std::function<int(int)> root = [&](int i) {
      return parent[i] == i ? i : parent[i] = root(parent[i]);
    };
    for (const ImagePair& pair : datasets[d].pairs) {
      const int a = root(pair.map_image), b = root(pair.view_image);
      parent[std::max(a, b)] = std::min(a, b);  // the root is the group's first image
    }
    for (size_t i = 0; i < parent.size(); ++i) group_of[d].push_back(root(static_cast<int>(i)));
  }
  std::vector<size_t> order(plan.units.size());
  for (size_t u = 0; u < order.size(); ++u) order[u] = u;
  const auto place = [&](size_t u) {
    const WorkUnit& unit = plan.units[u];
    return std::make_tuple(unit.frontend, unit.dataset, group_of[unit.dataset][unit.map_image]);
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return place(a) < place(b); });

  // marginal(u, set): the cost of unit u for a shard that already extracts `set`.
  const auto marginal = [&](size_t u, const std::set<ExtractionKey>& set) {
    std::int64_t cost = own_cost[u];
    for (const ExtractionKey& key : keys[u])
      if (set.count(key)) cost -= extract_cost[std::get<1>(key)];
    return cost;
  };
  const size_t total = order.size();
  std::vector<std::int64_t> rest_cost(total + 1, 0);  // of order[i..] as one shard
  {
    std::set<ExtractionKey> set;
    for (size_t i = total; i-- > 0;) {
      rest_cost[i] = rest_cost[i + 1] + marginal(order[i], set);
      set.insert(keys[order[i]].begin(), keys[order[i]].end());
    }
  }
  plan.shard_units.assign(count, {});
  plan.shard_costs.assign(count, 0);
  std::vector<std::set<ExtractionKey>> extracted(count);
  size_t next = 0;
  for (int s = 0; s < count; ++s) {
    const size_t shards_left = count - s;
    const std::int64_t target = rest_cost[next] / static_cast<std::int64_t>(shards_left);
    while (next < total) {
      const std::int64_t cost = marginal(order[next], extracted[s]);
      const bool last = shards_left == 1, empty = plan.shard_units[s].empty();
      // Leave at least one unit for each later shard; stop where the cut is nearest the target.
      if (!last && !empty &&
          (total - next < shards_left || 2 * (plan.shard_costs[s] + cost) - cost > 2 * target))
        break;
      plan.shard_units[s].push_back(static_cast<int>(order[next]));
      plan.shard_costs[s] += cost;
      extracted[s].insert(keys[order[next]].begin(), keys[order[next]].end());
      ++next;
    }
  }
  for (auto& units : plan.shard_units) std::sort(units.begin(), units.end());
  std::set<ExtractionKey> all;
  for (int s = 0; s < count; ++s) {
    plan.shard_extractions.push_back(extracted[s].size());
    all.insert(extracted[s].begin(), extracted[s].end());
  }
  plan.extractions = all.size();
  return plan;
}

Selection shard_selection(const ShardPlan& plan, const BenchConfig& bench, const ShardId& id,
                          const std::vector<Dataset>& datasets) {
  std::set<std::tuple<int, int, int>> chosen;
  for (int u : plan.shard_units.at(id.index - 1)) {
    const WorkUnit& unit = plan.units[u];
    chosen.emplace(unit.frontend, unit.dataset, unit.map_image);
  }
  return [chosen, frontend_of = frontend_groups(bench), &datasets](int p, int d, int pair) {
    return chosen.count({frontend_of[p], d, datasets[d].pairs[pair].map_image}) > 0;
  };
}

std::vector<bool> shard_images(const ShardPlan& plan, const ShardId& id, const Dataset& dataset,
                               int d) {
  std::vector<bool> wanted(dataset.image_paths.size(), false);
  for (int u : plan.shard_units.at(id.index - 1)) {
    const WorkUnit& unit = plan.units[u];
    if (unit.dataset != d) continue;
    wanted[unit.map_image] = true;
    for (int i : unit.pairs) wanted[dataset.pairs[i].view_image] = true;
  }
  return wanted;
}

void start_shard(const fs::path& out) {
  std::error_code error;
  fs::remove(out / "shard.json", error);
  if (error) throw Error((out / "shard.json").string() + ": cannot remove the previous run's "
                         "record (" + error.message() + ")");
}

void write_shard(const fs::path& out, const ShardRun& run, const std::vector<Dataset>& datasets,
                 const std::vector<PairResult>& results) {
  write_text(out / "results.csv", results_csv(results));
  copy_into(run.config_file, out / "config.json");
  nlohmann::json record;
  record["format"] = kShardFormat;
  record["shard"] = {{"index", run.id.index}, {"count", run.id.count}};
  record["config"] = {{"file", fs::absolute(run.config_file).lexically_normal().string()},
                      {"fnv1a64", hex64(fnv1a(read_file(run.config_file)))}};
  record["datasets"] = nlohmann::json::array();
  for (size_t d = 0; d < datasets.size(); ++d) {
    const Dataset& dataset = datasets[d];
    const fs::path copy = out / "datasets" / std::to_string(d + 1);
    nlohmann::json entry = {{"name", dataset.name},
                            {"folder", fs::absolute(dataset.folder).lexically_normal().string()}};
    for (const char* file : {"dataset.json", "pairs.csv"}) {
      copy_into(dataset.folder / file, copy / file);
      entry[std::string(file) == "pairs.csv" ? "pairs_csv_fnv1a64" : "dataset_json_fnv1a64"] =
          hex64(fnv1a(read_file(dataset.folder / file)));
    }
    nlohmann::json images = nlohmann::json::object();
    for (size_t i = 0; i < dataset.images.size(); ++i)
      if (!dataset.images[i].empty())
        images[dataset.image_paths[i]] = hex64(pixel_hash(dataset.images[i]));
    entry["images_fnv1a64"] = std::move(images);
    record["datasets"].push_back(std::move(entry));
  }
  record["results"] = results.size();
  record["threads"] = run.threads;
  record["wall_s"] = run.wall_s;
  // Last: a shard killed before or while writing it has no record, or one that does not parse.
  write_text(out / "shard.json", record.dump(2) + "\n");
}

MergedShards merge_shards(const std::vector<fs::path>& folders) {
  if (folders.empty()) throw Error("expected at least one shard folder");
  std::vector<ShardRecord> records;
  for (const fs::path& folder : folders) records.push_back(read_record(folder));
  const ShardRecord& first = records.front();
  const int count = first.id.count;
  std::vector<const ShardRecord*> by_index(count, nullptr);
  for (const ShardRecord& r : records) {
    const std::string where = r.folder.string() + ": shard " + shard_name(r.id);
    if (r.id.count != count)
      throw Error(where + ", but " + first.folder.string() + " is shard " + shard_name(first.id) +
                  "; expected shards of one split");
    if (r.config_hash != first.config_hash)
      throw Error(where + " was made with another bench config (" +
                  r.json["config"]["file"].get<std::string>() + ", fnv1a64 " + r.config_hash +
                  ") than " + first.folder.string() + " (" +
                  first.json["config"]["file"].get<std::string>() + ", fnv1a64 " +
                  first.config_hash + ")");
    const std::string difference =
        dataset_difference(r.json["datasets"], first.json["datasets"]);
    if (!difference.empty())
      throw Error(where + " was made from other datasets than " + first.folder.string() + ": " +
                  difference);
    const ShardRecord*& slot = by_index[r.id.index - 1];
    if (slot)
      throw Error(r.folder.string() + " and " + slot->folder.string() + " are both shard " +
                  shard_name(r.id) + "; expected each shard once");
    slot = &r;
  }
  for (int k = 0; k < count; ++k)
    if (!by_index[k])
      throw Error("shard " + shard_name({k + 1, count}) + " is missing; got " +
                  std::to_string(records.size()) + " of " + std::to_string(count) +
                  " shard folders, expected each of 1/" + std::to_string(count) + " to " +
                  std::to_string(count) + "/" + std::to_string(count));

  // The config and datasets as the shards saw them, from the first shard's copies.
  MergedShards merged;
  const fs::path config_copy = first.folder / "config.json";
  if (hex64(fnv1a(read_file(config_copy))) != first.config_hash)
    throw Error(config_copy.string() + ": differs from the config the shard was made with");
  merged.bench = load_bench_config(config_copy);
  for (size_t d = 0; d < first.json["datasets"].size(); ++d) {
    const nlohmann::json& entry = first.json["datasets"][d];
    const fs::path copy = first.folder / "datasets" / std::to_string(d + 1);
    for (const char* file : {"dataset.json", "pairs.csv"}) {
      const std::string field =
          std::string(file) == "pairs.csv" ? "pairs_csv_fnv1a64" : "dataset_json_fnv1a64";
      if (hex64(fnv1a(read_file(copy / file))) != entry[field])
        throw Error((copy / file).string() + ": differs from the file the shard was made from");
    }
    Dataset dataset = load_dataset(copy, /*read_all_images=*/false);
    dataset.name = entry["name"];
    dataset.folder = entry.value("folder", copy.string());
    merged.datasets.push_back(std::move(dataset));
  }

  // Each shard must hold exactly its part of the plan, so that nothing is lost or counted twice.
  const ShardPlan plan = plan_shards(merged.bench, merged.datasets, count);
  for (int k = 0; k < count; ++k) {
    const ShardRecord& r = *by_index[k];
    const fs::path file = r.folder / "results.csv";
    std::vector<PairResult> results = parse_results(file);
    const Selection selected = shard_selection(plan, merged.bench, r.id, merged.datasets);
    size_t expected = 0;
    for (const int u : plan.shard_units[k]) {
      const WorkUnit& unit = plan.units[u];
      size_t pipelines = 0;
      for (size_t p = 0; p < merged.bench.pipelines.size(); ++p)
        pipelines += selected(static_cast<int>(p), unit.dataset, unit.pairs.front());
      expected += pipelines * unit.pairs.size() * merged.bench.conditions.size();
    }
    std::set<std::tuple<int, int, int, int>> seen;
    for (const PairResult& result : results) {
      const bool known =
          result.pipeline >= 0 && result.pipeline < static_cast<int>(merged.bench.pipelines.size()) &&
          result.dataset >= 0 && result.dataset < static_cast<int>(merged.datasets.size()) &&
          result.condition >= 0 &&
          result.condition < static_cast<int>(merged.bench.conditions.size()) && result.pair >= 0 &&
          result.pair < static_cast<int>(merged.datasets[result.dataset].pairs.size());
      if (!known || !selected(result.pipeline, result.dataset, result.pair) ||
          !seen.emplace(result.pipeline, result.dataset, result.condition, result.pair).second)
        throw Error(file.string() + ": holds a result that is not shard " + shard_name(r.id) +
                    "'s part of the work (made by another version of bearnav bench?)");
    }
    if (results.size() != expected || results.size() != r.json["results"].get<size_t>())
      throw Error(file.string() + ": holds " + std::to_string(results.size()) +
                  " results; shard " + shard_name(r.id) + " has " + std::to_string(expected));
    merged.results.insert(merged.results.end(), results.begin(), results.end());
    merged.wall_s.push_back(r.json.value("wall_s", 0.0));
  }
  std::sort(merged.results.begin(), merged.results.end(),
            [](const PairResult& a, const PairResult& b) {
              return std::tie(a.pipeline, a.dataset, a.condition, a.pair) <
                     std::tie(b.pipeline, b.dataset, b.condition, b.pair);
            });
  return merged;
}

}  // namespace bearnav::bench
