#pragma once
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "bearnav/config.hpp"
#include "bearnav/features.hpp"
#include "bearnav/registry.hpp"
#include "bearnav/voting.hpp"

namespace bearnav {

struct Features {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  // one row per keypoint
  DescriptorInfo info;
};

struct ExtractTiming {
  double detect_ms = 0.0;
  double describe_ms = 0.0;
};

// A detector paired with a descriptor. When both are the same plugin with the same parameters
// one object serves both halves, so work they share (ORB's pyramid) is done once.
class BEARNAV_API FeaturePipeline {
 public:
  FeaturePipeline(std::shared_ptr<FeatureFrontend> detector,
                  std::shared_ptr<FeatureFrontend> descriptor, std::string detector_name,
                  std::string descriptor_name);

  // Accepts greyscale or BGR; converts to 8-bit greyscale first. Plugins may carry state from one
  // image to the next (an adaptive threshold), as a live teach or repeat wants.
  Features extract(const cv::Mat& image, ExtractTiming* timing = nullptr) const;
  // Forgets that state, so that the next image is extracted as by a fresh pipeline.
  void reset() const;
  DescriptorInfo descriptor_info() const { return descriptor_->descriptor_info(); }
  // "agast+brief", or "orb" when one plugin does both.
  std::string name() const;
  const std::string& detector_name() const { return detector_name_; }
  const std::string& descriptor_name() const { return descriptor_name_; }
  const FeatureFrontend& detector() const { return *detector_; }
  const FeatureFrontend& descriptor() const { return *descriptor_; }

 private:
  std::shared_ptr<FeatureFrontend> detector_;
  std::shared_ptr<FeatureFrontend> descriptor_;
  std::string detector_name_;
  std::string descriptor_name_;
};

struct MatchingParams {
  double ratio = 0.7;        // Lowe's test: best distance < ratio * second best; 1 disables it
  bool cross_check = false;  // keep a pair only if each is the other's nearest neighbour
  // Only pairs with |view y - map y| <= max_vertical_px are candidates, for every neighbour above.
  // The limit is not read from the config: when prune_vertical is set, an Aligner takes it from
  // its voting strategy (max_vertical_displacement()), the one place the limit is set. Pruning
  // changes estimates (a view feature whose nearest map feature lies beyond the limit, a match
  // the vote discards, pairs with its nearest one within the limit instead), so it is opt-in.
  bool prune_vertical = false;
  double max_vertical_px = std::numeric_limits<double>::infinity();
};

// Exact brute-force matching with the descriptor's declared norm: the same pairs as cv::BFMatcher
// (knnMatch with a mask for the vertical limit; equal distances go to the lower index), computed
// on the fastest path this CPU runs (matcher.hpp). Throws Error when the two feature sets have
// different descriptor types.
BEARNAV_API std::vector<Match> match_features(const Features& map, const Features& view,
                                              const MatchingParams& params);

struct AlignTiming {
  ExtractTiming map;
  ExtractTiming view;
  double match_ms = 0.0;
  double vote_ms = 0.0;
};

struct AlignResult {
  VoteResult vote;
  std::vector<Match> matches;
  Features map_features;
  Features view_features;
  AlignTiming timing;
};

// Frontend + matcher + voting: the heading estimate between a taught image and the current view.
class BEARNAV_API Aligner {
 public:
  Aligner(std::shared_ptr<const FeaturePipeline> pipeline, MatchingParams matching,
          std::shared_ptr<VotingStrategy> voting);

  // Each image is extracted as by a fresh pipeline (the pipeline is reset before each), as the
  // bench extracts every image, so that both give one estimate for one pair. Throws Error when
  // the images differ in height (their rows would not correspond).
  AlignResult align(const cv::Mat& map_image, const cv::Mat& view_image) const;
  // For maps whose features were computed earlier; the timing has no extraction part.
  AlignResult align(const Features& map, const Features& view, const cv::Size& image_size) const;

  const FeaturePipeline& pipeline() const { return *pipeline_; }

 private:
  std::shared_ptr<const FeaturePipeline> pipeline_;
  MatchingParams matching_;
  std::shared_ptr<VotingStrategy> voting_;
};

// Builds the pieces a config names. The registry searches the config's plugin_paths first, then
// the default search path. Every error names the config file and the JSON pointer.
BEARNAV_API PluginRegistry make_registry(const Config& config);

// Creates the plugin the config names at `pointer` (a {name, params} spec such as "/voting").
BEARNAV_API std::shared_ptr<Plugin> make_plugin(const Config& config,
                                                const PluginRegistry& registry,
                                                const std::string& pointer, PluginKind kind);
template <class Interface>
std::shared_ptr<Interface> make_plugin_as(const Config& config, const PluginRegistry& registry,
                                          const std::string& pointer, PluginKind kind) {
  auto typed = std::dynamic_pointer_cast<Interface>(make_plugin(config, registry, pointer, kind));
  if (!typed)
    throw Error(config.origin() + ": " + pointer +
                "/name: the plugin does not implement the interface of its kind");
  return typed;
}
BEARNAV_API std::shared_ptr<FeaturePipeline> make_pipeline(const Config& config,
                                                           const PluginRegistry& registry);
BEARNAV_API MatchingParams make_matching(const Config& config);
BEARNAV_API std::shared_ptr<VotingStrategy> make_voting(const Config& config,
                                                        const PluginRegistry& registry);
BEARNAV_API Aligner make_aligner(const Config& config, const PluginRegistry& registry);

}  // namespace bearnav
