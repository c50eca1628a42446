#include <cmath>
#include <iostream>

#include "bearnav/image_io.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/synthetic.hpp"
#include "bearnav/viz.hpp"
#include "command.hpp"

namespace bearnav::cli {
namespace {

// The built-in pair: the size of the shared datasets' images and a shift that is not a multiple
// of the histogram's bin width, so the refinement within the bin is exercised too.
constexpr int kBuiltinShiftPx = 37;
const cv::Size kBuiltinSize(1024, 384);

int align_command(int argc, char** argv) {
  Args args("bearnav align [MAP_IMAGE VIEW_IMAGE] [--config FILE] [--viz OUT.png] [--runs N]",
            "Estimates the horizontal shift (view x - map x, in pixels) between a taught image and "
            "a current view with the frontend, matcher and voting strategy the config names. "
            "Without images it aligns a built-in generated pair whose true shift is known.");
  args.positional("MAP_IMAGE", "the image taken when the path was taught", false)
      .positional("VIEW_IMAGE", "the current view", false)
      .option("config", "FILE", "JSON config (see configs/); the built-in default when absent")
      .option("viz", "OUT.png", "write both images with inlier/outlier matches and the votes")
      .option("runs", "N", "align N times and report the mean time per call", "1");
  if (!args.parse(argc, argv)) return 0;
  if (args.has("MAP_IMAGE") != args.has("VIEW_IMAGE"))
    throw Error("give both MAP_IMAGE and VIEW_IMAGE, or neither for the built-in pair");
  const int runs = args.get_int("runs");
  if (runs < 1) throw Error("--runs: expected an integer >= 1, got " + std::to_string(runs));

  const Config config = config_option(args);
  cv::Mat map_image, view_image;
  std::optional<int> true_shift;
  if (args.has("MAP_IMAGE")) {
    map_image = read_gray_image(args.get("MAP_IMAGE"));
    view_image = read_gray_image(args.get("VIEW_IMAGE"));
  } else {
    const SyntheticPair pair = synthetic_pair(kBuiltinSize, kBuiltinShiftPx, 1);
    map_image = pair.map;
    view_image = pair.view;
    true_shift = pair.shift_px;
  }

  const PluginRegistry registry = make_registry(config);
  const Aligner aligner = make_aligner(config, registry);
  AlignResult result;
  double total_ms = 0.0;
  for (int run = 0; run < runs; ++run) {
    result = aligner.align(map_image, view_image);
    const AlignTiming& t = result.timing;
    total_ms += t.map.detect_ms + t.map.describe_ms + t.view.detect_ms + t.view.describe_ms +
                t.match_ms + t.vote_ms;
  }

  const AlignTiming& t = result.timing;
  std::cout << "config:    " << config.origin() << "\n"
            << "pipeline:  " << aligner.pipeline().name() << ", voting "
            << config.plugin("/voting").name << "\n"
            << "images:    " << (true_shift ? "built-in pair" : args.get("MAP_IMAGE") + " -> " +
                                                                     args.get("VIEW_IMAGE"))
            << " (" << view_image.cols << "x" << view_image.rows << ")\n"
            << "features:  " << result.map_features.keypoints.size() << " map, "
            << result.view_features.keypoints.size() << " view; " << result.matches.size()
            << " matches\n";
  if (result.vote.conclusive) {
    std::cout << cv::format("shift:     %+.1f px (support %d, confidence %.2f)\n",
                            result.vote.shift_px, result.vote.support, result.vote.confidence);
    if (true_shift)
      std::cout << cv::format("truth:     %+d px (error %.1f px)\n", *true_shift,
                              result.vote.shift_px - *true_shift);
  } else {
    std::cout << "shift:     inconclusive (support " << result.vote.support
              << "); a robot would steer by the path profile alone\n";
  }
  std::cout << cv::format(
      "time:      %.1f ms per align call (detect %.1f + describe %.1f per image, match %.1f, "
      "vote %.2f; last of %d runs)\n",
      total_ms / runs, (t.map.detect_ms + t.view.detect_ms) / 2,
      (t.map.describe_ms + t.view.describe_ms) / 2, t.match_ms, t.vote_ms, runs);
  if (args.has("viz")) {
    write_image_atomically(args.get("viz"), draw_alignment(map_image, view_image, result));
    std::cout << "picture:   " << args.get("viz") << "\n";
  }
  return 0;
}

}  // namespace

BEARNAV_COMMAND(align, "align", "estimate the heading shift between two images", align_command);

}  // namespace bearnav::cli
