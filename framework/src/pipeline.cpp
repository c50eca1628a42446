#include "bearnav/pipeline.hpp"

#include <chrono>

#include "bearnav/error.hpp"
#include "bearnav/image_io.hpp"

namespace bearnav {
namespace {

using Clock = std::chrono::steady_clock;

double elapsed_ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

}  // namespace

FeaturePipeline::FeaturePipeline(std::shared_ptr<FeatureFrontend> detector,
                                 std::shared_ptr<FeatureFrontend> descriptor,
                                 std::string detector_name, std::string descriptor_name)
    : detector_(std::move(detector)),
      descriptor_(std::move(descriptor)),
      detector_name_(std::move(detector_name)),
      descriptor_name_(std::move(descriptor_name)) {}

std::string FeaturePipeline::name() const {
  return detector_ == descriptor_ ? detector_name_ : detector_name_ + "+" + descriptor_name_;
}

void FeaturePipeline::reset() const {
  detector_->reset();
  if (descriptor_ != detector_) descriptor_->reset();
}

Features FeaturePipeline::extract(const cv::Mat& image, ExtractTiming* timing) const {
  const cv::Mat gray = to_gray(image);
  Features features;
  features.info = descriptor_->descriptor_info();
  ExtractTiming spent;
  const auto start = Clock::now();
  if (detector_ == descriptor_) {
    detector_->detect_and_compute(gray, features.keypoints, features.descriptors);
    spent.detect_ms = elapsed_ms(start);
  } else {
    detector_->detect(gray, features.keypoints);
    spent.detect_ms = elapsed_ms(start);
    const auto describe_start = Clock::now();
    descriptor_->compute(gray, features.keypoints, features.descriptors);
    spent.describe_ms = elapsed_ms(describe_start);
  }
  if (features.descriptors.rows != static_cast<int>(features.keypoints.size()))
    throw Error("feature plugin '" + descriptor_name_ + "' returned " +
                std::to_string(features.descriptors.rows) + " descriptors for " +
                std::to_string(features.keypoints.size()) + " keypoints");
  if (timing) *timing = spent;
  return features;
}

Aligner::Aligner(std::shared_ptr<const FeaturePipeline> pipeline, MatchingParams matching,
                 std::shared_ptr<VotingStrategy> voting)
    : pipeline_(std::move(pipeline)), matching_(matching), voting_(std::move(voting)) {
  matching_.max_vertical_px = matching_.prune_vertical
                                  ? voting_->max_vertical_displacement()
                                  : std::numeric_limits<double>::infinity();
}

AlignResult Aligner::align(const cv::Mat& map_image, const cv::Mat& view_image) const {
  if (map_image.rows != view_image.rows)
    throw Error("the images differ in height (" + std::to_string(map_image.rows) + " and " +
                std::to_string(view_image.rows) +
                " rows); the map and the view must come from the same camera");
  ExtractTiming map_timing, view_timing;
  pipeline_->reset();
  Features map = pipeline_->extract(map_image, &map_timing);
  pipeline_->reset();
  Features view = pipeline_->extract(view_image, &view_timing);
  AlignResult result = align(map, view, view_image.size());
  result.map_features = std::move(map);
  result.view_features = std::move(view);
  result.timing.map = map_timing;
  result.timing.view = view_timing;
  return result;
}

AlignResult Aligner::align(const Features& map, const Features& view,
                           const cv::Size& image_size) const {
  AlignResult result;
  auto start = Clock::now();
  result.matches = match_features(map, view, matching_);
  result.timing.match_ms = elapsed_ms(start);
  start = Clock::now();
  result.vote = voting_->vote(result.matches, image_size);
  result.timing.vote_ms = elapsed_ms(start);
  return result;
}

PluginRegistry make_registry(const Config& config) {
  std::vector<std::filesystem::path> paths = config.plugin_paths();
  for (auto& p : PluginRegistry::default_search_path()) paths.push_back(p);
  return PluginRegistry(paths);
}

std::shared_ptr<Plugin> make_plugin(const Config& config, const PluginRegistry& registry,
                                    const std::string& pointer, PluginKind kind) {
  const PluginSpec spec = config.plugin(pointer);
  try {
    return registry.create(spec.name, kind, spec.params);
  } catch (const ParamError& e) {
    throw Error(config.origin() + ": " + pointer + "/params" + e.pointer() + ": " + e.problem());
  } catch (const Error& e) {
    throw Error(config.origin() + ": " + pointer + "/name: " + e.what());
  }
}

std::shared_ptr<FeaturePipeline> make_pipeline(const Config& config,
                                               const PluginRegistry& registry) {
  const PluginSpec detector_spec = config.plugin("/feature/detector");
  const PluginSpec descriptor_spec = config.plugin("/feature/descriptor");
  auto detector =
      make_plugin_as<FeatureFrontend>(config, registry, "/feature/detector", PluginKind::Feature);
  if (!detector->can_detect())
    throw Error(config.origin() + ": /feature/detector/name: '" + detector_spec.name +
                "' only describes keypoints; name a detector (for example orb, agast or surf)");
  std::shared_ptr<FeatureFrontend> descriptor = detector;
  if (descriptor_spec.name != detector_spec.name || descriptor_spec.params != detector_spec.params)
    descriptor = make_plugin_as<FeatureFrontend>(config, registry, "/feature/descriptor",
                                                 PluginKind::Feature);
  if (!descriptor->can_describe())
    throw Error(config.origin() + ": /feature/descriptor/name: '" + descriptor_spec.name +
                "' only detects keypoints; name a descriptor (for example brief, orb or surf)");
  // A detector trimming to a feature count must not spend it on keypoints the descriptor drops.
  if (descriptor != detector) detector->set_detection_border(descriptor->descriptor_border());
  return std::make_shared<FeaturePipeline>(detector, descriptor, detector_spec.name,
                                           descriptor_spec.name);
}

MatchingParams make_matching(const Config& config) {
  return config.annotate([&] {
    const Params section = config.section("/matching");
    MatchingParams matching;
    matching.ratio = section.number_in("ratio", 0.0, 1.0);
    matching.cross_check = section.boolean("cross_check");
    matching.prune_vertical = section.boolean("prune_vertical");
    return matching;
  });
}

std::shared_ptr<VotingStrategy> make_voting(const Config& config, const PluginRegistry& registry) {
  return make_plugin_as<VotingStrategy>(config, registry, "/voting", PluginKind::Voting);
}

Aligner make_aligner(const Config& config, const PluginRegistry& registry) {
  return Aligner(make_pipeline(config, registry), make_matching(config),
                 make_voting(config, registry));
}

}  // namespace bearnav
