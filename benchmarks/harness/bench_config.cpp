#include "bench_config.hpp"

#include <set>

#include "bearnav/error.hpp"
#include "bearnav/file_io.hpp"
#include "bearnav/params.hpp"
#include "bearnav/pipeline.hpp"
#include "night.hpp"

namespace fs = std::filesystem;

namespace bearnav::bench {
namespace {

const nlohmann::json& bench_defaults() {
  static const nlohmann::json defaults = nlohmann::json::parse(R"({
    "seed": 1,
    "threads": 0,
    "recorded": true,
    "common": {},
    "pipelines": [],
    "conditions": []
  })");
  return defaults;
}

const nlohmann::json& pipeline_defaults() {
  static const nlohmann::json defaults = nlohmann::json::parse(R"({
    "label": "",
    "config": {},
    "sweep": {"pointer": "", "values": []}
  })");
  return defaults;
}

const nlohmann::json& condition_defaults() {
  static const nlohmann::json defaults =
      nlohmann::json::parse(R"({"label": "", "transforms": []})");
  return defaults;
}

std::string value_text(const nlohmann::json& value) {
  return value.is_string() ? value.get<std::string>() : value.dump();
}

// Builds the pipeline and its voting once, so a misspelt plugin or parameter stops the run here.
PipelineRun make_run(const std::string& label, const std::string& family,
                     const std::string& sweep_parameter, const nlohmann::json& sweep_value,
                     const nlohmann::json& fragment, const std::string& origin) {
  Config config = Config::from_json(fragment, origin);
  PluginRegistry registry = make_registry(config);
  make_pipeline(config, registry);
  make_voting(config, registry);
  make_matching(config);
  return PipelineRun{label, family, sweep_parameter,
                     sweep_value.is_number() ? sweep_value.get<double>() : 0.0, std::move(config),
                     std::move(registry)};
}

// Sets `target` in `fragment`, reading a plugin named by a bare string ("detector": "agast") as
// {"name": "agast", "params": {}} so that a sweep can reach into its params.
void set_swept_value(nlohmann::json& fragment, const nlohmann::json::json_pointer& target,
                     const nlohmann::json& value) {
  nlohmann::json::json_pointer prefix;
  std::vector<std::string> tokens;
  for (auto parent = target; !parent.empty(); parent = parent.parent_pointer())
    tokens.insert(tokens.begin(), parent.back());
  for (const std::string& token : tokens) {
    if (fragment.contains(prefix) && fragment[prefix].is_string())
      fragment[prefix] = {{"name", fragment[prefix]}, {"params", nlohmann::json::object()}};
    prefix /= token;
  }
  fragment[target] = value;
}

std::vector<PipelineRun> expand_pipeline(const nlohmann::json& entry, const std::string& file,
                                         const std::string& pointer) {
  const Params p(entry, pointer);
  const std::string label = p.string("label");
  if (label.empty()) throw ParamError(pointer + "/label", "expected a non-empty name");
  const nlohmann::json& fragment = p.raw("config");
  if (!fragment.is_object()) throw ParamError(pointer + "/config", "expected a bearnav config object");
  const Params sweep(p.raw("sweep"), pointer + "/sweep");
  const std::string swept = sweep.string("pointer");
  const nlohmann::json& values = sweep.raw("values");
  if (swept.empty()) {
    if (!values.empty()) throw ParamError(pointer + "/sweep/pointer", "expected the JSON pointer "
                                          "of the swept parameter, e.g. /feature/detector/params/"
                                          "max_features");
    return {};
  }
  if (!values.is_array() || values.empty())
    throw ParamError(pointer + "/sweep/values", "expected a non-empty list of values");
  nlohmann::json::json_pointer target;
  try {
    target = nlohmann::json::json_pointer(swept);
  } catch (const nlohmann::json::exception&) {
    throw ParamError(pointer + "/sweep/pointer", "expected a JSON pointer starting with '/'");
  }
  if (target.empty()) throw ParamError(pointer + "/sweep/pointer", "expected a non-empty pointer");
  std::vector<PipelineRun> runs;
  for (size_t i = 0; i < values.size(); ++i) {
    nlohmann::json point = fragment;
    try {
      set_swept_value(point, target, values[i]);
    } catch (const nlohmann::json::exception&) {
      throw ParamError(pointer + "/sweep/pointer", "cannot set " + swept + " in the config; "
                                                   "expected a path through objects");
    }
    const std::string name = label + " " + target.back() + "=" + value_text(values[i]);
    runs.push_back(make_run(name, label, target.back(), values[i], point,
                            file + ": " + pointer + "/config (sweep value " + value_text(values[i]) +
                                ")"));
  }
  return runs;
}

}  // namespace

BenchConfig load_bench_config(const fs::path& file) {
  const nlohmann::json user = read_json_file(file, "bench config", /*allow_comments=*/true);
  const std::string origin = file.string();
  try {
    const Params top(merge_checked(bench_defaults(), user, "", {"common"}));
    BenchConfig bench;
    bench.seed = static_cast<std::uint64_t>(top.integer_in("seed", 0, 1 << 30));
    bench.threads = top.integer_in("threads", 0, 256);

    if (top.boolean("recorded")) bench.conditions.push_back(Condition{"recorded"});
    const nlohmann::json& conditions = top.raw("conditions");
    if (!conditions.is_array()) throw ParamError("/conditions", "expected a list");
    for (size_t i = 0; i < conditions.size(); ++i) {
      const std::string pointer = "/conditions/" + std::to_string(i);
      const Params c(merge_checked(condition_defaults(), conditions[i], pointer), pointer);
      const std::string label = c.string("label");
      if (label.empty()) throw ParamError(pointer + "/label", "expected a non-empty name");
      const nlohmann::json& transforms = c.raw("transforms");
      try {
        check_transforms(transforms);
      } catch (const ParamError& e) {
        throw ParamError(pointer + "/transforms" + e.pointer(), e.problem());
      }
      if (transforms.empty())
        throw ParamError(pointer + "/transforms", "expected at least one transform step");
      // Every result under a transform carries the word, so nobody mistakes it for real night.
      bench.conditions.push_back(Condition{"synthetic " + label, transforms});
    }
    if (bench.conditions.empty())
      throw ParamError("/recorded", "is false and no conditions are listed; nothing to run");

    // A config fragment under every pipeline's own: the pipeline's keys win, objects merge.
    const nlohmann::json& common = top.raw("common");
    if (!common.is_object()) throw ParamError("/common", "expected a bearnav config object");
    const nlohmann::json& pipelines = top.raw("pipelines");
    if (!pipelines.is_array() || pipelines.empty())
      throw ParamError("/pipelines", "expected a non-empty list of pipelines");
    std::set<std::string> labels;
    for (size_t i = 0; i < pipelines.size(); ++i) {
      const std::string pointer = "/pipelines/" + std::to_string(i);
      nlohmann::json entry = merge_checked(pipeline_defaults(), pipelines[i], pointer, {"config"});
      nlohmann::json config = common;
      config.merge_patch(entry["config"]);
      entry["config"] = std::move(config);
      std::vector<PipelineRun> runs = expand_pipeline(entry, origin, pointer);
      if (runs.empty())
        runs.push_back(make_run(entry["label"], entry["label"], "", nullptr, entry["config"],
                                origin + ": " + pointer + "/config"));
      if (!labels.insert(runs.front().family).second)
        throw ParamError(pointer + "/label", "\"" + runs.front().family +
                                                 "\" is used twice; expected unique labels");
      for (auto& run : runs) bench.pipelines.push_back(std::move(run));
    }
    return bench;
  } catch (const ParamError& e) {
    throw Error(origin + ": " + e.pointer() + ": " + e.problem());
  }
}

}  // namespace bearnav::bench
