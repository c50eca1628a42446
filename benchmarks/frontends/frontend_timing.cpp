// `bearnav frontend-timing`: time per image of feature frontends, each created by name through the
// plugin registry from a config, at the image sizes robots use, on 1 and 2 threads.
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bearnav/cli_args.hpp"
#include "bearnav/config.hpp"
#include "bearnav/error.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/synthetic.hpp"

namespace fs = std::filesystem;

namespace {

struct Frontend {
  std::string label;
  // Config "feature" section; `threads` is filled in for plugins that take it.
  nlohmann::json feature;
  bool has_threads_param;
};

struct TestImage {
  std::string label;
  cv::Mat image;
};

// Real photographs when the shared datasets are beside the checkout (the original system's
// 640x480 robot camera and the 1024x384 pair sets), the built-in texture otherwise.
std::vector<TestImage> test_images(const fs::path& datasets) {
  const fs::path outdoor = datasets / "spot-courtyard/bearnav2-map/30.622272491455078.jpg";
  const fs::path campus = datasets / "michigan/images/p01/m06.png";
  std::vector<TestImage> images;
  if (fs::exists(outdoor) && fs::exists(campus)) {
    const cv::Mat spot = bearnav::read_gray_image(outdoor);
    cv::Mat small;
    cv::resize(spot, small, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
    images.push_back({"640x480 spot-courtyard", spot});
    images.push_back({"1024x384 michigan", bearnav::read_gray_image(campus)});
    images.push_back({"320x240 spot-courtyard", small});
  } else {
    std::printf("(shared datasets not found at %s: timing the built-in procedural texture)\n",
                datasets.string().c_str());
    for (const cv::Size size : {cv::Size(640, 480), cv::Size(1024, 384), cv::Size(320, 240)})
      images.push_back({std::to_string(size.width) + "x" + std::to_string(size.height) +
                            " synthetic",
                        bearnav::procedural_texture(size, 1)});
  }
  return images;
}

std::vector<Frontend> frontends(double hessian_threshold) {
  const nlohmann::json surf = {{"hessian_threshold", hessian_threshold}};
  nlohmann::json upright = surf;
  upright["upright"] = true;
  return {
      {"surf", {{"detector", {{"name", "surf"}, {"params", surf}}}}, true},
      {"upright surf", {{"detector", {{"name", "surf"}, {"params", upright}}}}, true},
      {"surf+brief",
       {{"detector", {{"name", "surf"}, {"params", surf}}}, {"descriptor", "brief"}},
       true},
      {"orb", {{"detector", "orb"}}, false},
      {"agast+brief", {{"detector", "agast"}, {"descriptor", "brief"}}, false},
  };
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  bearnav::cli::Args args(
      "bearnav frontend-timing [--repeats N] [--hessian-threshold T] [--datasets DIR]",
      "Times feature extraction (detect + describe) per image for surf, upright surf, surf+brief, "
      "orb and agast+brief on 640x480, 1024x384 and 320x240 images, 1 and 2 threads; prints the "
      "median of N runs and the keypoint count. Frontends whose plugin is absent are skipped.");
  args.option("repeats", "N", "timed runs per case", "15")
      .option("hessian-threshold", "T", "SURF's threshold (400 is the original system's)", "400")
      .option("datasets", "DIR",
              "the shared datasets, for real photographs; the default is where they sit beside a "
              "checkout, for a run from its root",
              "../shared/datasets");
  int repeats = 0;
  double hessian_threshold = 0;
  try {
    if (!args.parse(argc, argv)) return 0;
    repeats = args.get_int("repeats");
    hessian_threshold = args.get_number("hessian-threshold");
    if (repeats < 1 || hessian_threshold <= 0)
      throw bearnav::Error("--repeats and --hessian-threshold must be positive");
  } catch (const bearnav::Error& e) {
    std::fprintf(stderr, "bearnav frontend-timing: %s\n", e.what());
    return 2;
  }

  const fs::path datasets = args.get("datasets");
  try {
    const auto images = test_images(datasets);
    const bearnav::Config base = bearnav::Config::builtin_default();
    const bearnav::PluginRegistry registry = bearnav::make_registry(base);
    std::printf("%-14s %-24s %7s %10s %10s %9s\n", "frontend", "image", "threads", "ms/image",
                "min ms", "keypoints");
    for (const auto& frontend : frontends(hessian_threshold)) {
      for (int threads : {1, 2}) {
        nlohmann::json feature = frontend.feature;
        if (frontend.has_threads_param) feature["detector"]["params"]["threads"] = threads;
        std::shared_ptr<bearnav::FeaturePipeline> pipeline;
        try {
          const auto config =
              bearnav::Config::from_json({{"feature", feature}}, "frontend-timing " + frontend.label);
          pipeline = bearnav::make_pipeline(config, registry);
        } catch (const bearnav::Error& e) {
          std::printf("%-14s skipped: %s\n", frontend.label.c_str(), e.what());
          break;
        }
        // OpenCV-backed plugins parallelise through OpenCV's own pool.
        cv::setNumThreads(threads);
        for (const auto& test : images) {
          std::vector<double> ms;
          std::size_t keypoints = 0;
          for (int run = 0; run < repeats + 1; ++run) {
            const auto start = std::chrono::steady_clock::now();
            const bearnav::Features features = pipeline->extract(test.image);
            const auto stop = std::chrono::steady_clock::now();
            keypoints = features.keypoints.size();
            // The first run pays for page faults and lazily built tables.
            if (run > 0) ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
          }
          std::printf("%-14s %-24s %7d %10.2f %10.2f %9zu\n", frontend.label.c_str(),
                      test.label.c_str(), threads, median(ms),
                      *std::min_element(ms.begin(), ms.end()), keypoints);
        }
      }
    }
  } catch (const bearnav::Error& e) {
    std::fprintf(stderr, "bearnav frontend-timing: %s\n", e.what());
    return 1;
  }
  return 0;
}
