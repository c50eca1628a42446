#include <chrono>
#include <iostream>
#include <opencv2/core/persistence.hpp>

#include "bearnav/file_io.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/pipeline.hpp"
#include "command.hpp"

namespace fs = std::filesystem;

namespace bearnav::cli {
namespace {

int features_command(int argc, char** argv) {
  Args args("bearnav features IMAGE --out FILE.yml [--config FILE]",
            "Detects and describes the features of one image with the config's frontend and "
            "writes them in OpenCV FileStorage YAML: 'keypoints' (x, y, size, angle, response, "
            "octave, class_id per keypoint, as cv::read reads them) and 'descriptors'.");
  args.positional("IMAGE", "the image to process")
      .option("out", "FILE.yml", "where to write the keypoints and descriptors")
      .option("config", "FILE", "JSON config (see configs/); the built-in default when absent");
  if (!args.parse(argc, argv)) return 0;
  if (!args.has("out")) throw Error("missing --out FILE.yml");
  const fs::path out = args.get("out");
  const std::string extension = out.extension().string();
  if (extension != ".yml" && extension != ".yaml")
    throw Error(out.string() + ": expected a .yml or .yaml file name");

  const Config config = config_option(args);
  const cv::Mat image = read_gray_image(args.get("IMAGE"));
  const PluginRegistry registry = make_registry(config);
  const auto pipeline = make_pipeline(config, registry);
  ExtractTiming timing;
  const Features features = pipeline->extract(image, &timing);

  write_file_atomically(out, [&](const fs::path& temp) {
    cv::FileStorage storage(temp.string(), cv::FileStorage::WRITE);
    if (!storage.isOpened()) throw Error(out.string() + ": cannot write (is the folder writable?)");
    storage << "frontend" << pipeline->name();
    storage << "image_width" << image.cols << "image_height" << image.rows;
    cv::write(storage, "keypoints", features.keypoints);
    storage << "descriptors" << features.descriptors;
    storage.release();
  });
  std::cout << pipeline->name() << ": " << features.keypoints.size() << " keypoints, "
            << features.descriptors.cols << "-element descriptors, "
            << cv::format("detect %.1f ms, describe %.1f ms", timing.detect_ms, timing.describe_ms)
            << "\nwritten: " << out.string() << "\n";
  return 0;
}

}  // namespace

BEARNAV_COMMAND(features, "features", "write one image's keypoints and descriptors as YAML",
                features_command);

}  // namespace bearnav::cli
