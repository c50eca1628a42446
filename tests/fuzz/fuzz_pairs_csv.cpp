// The benchmark's dataset loader: the input as pairs.csv beside a fixed dataset.json and two small
// images. A bad pairs.csv must be an Error naming the line and column.
#include <opencv2/imgcodecs.hpp>

#include "bearnav/error.hpp"
#include "bearnav/synthetic.hpp"
#include "dataset.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path folder = [] {
    const auto dir = bearnav::fuzz::scratch() / "dataset";
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "dataset.json") << R"({"name": "fuzz", "tolerance_px": 35})";
    const bearnav::SyntheticPair pair = bearnav::synthetic_pair({48, 32}, 4, 1);
    cv::imwrite((dir / "a.png").string(), pair.map);
    cv::imwrite((dir / "b.png").string(), pair.view);
    cv::imwrite((dir / "c.png").string(), pair.view.rowRange(0, 16));
    return dir;
  }();
  bearnav::fuzz::write_file(folder / "pairs.csv", data, size);
  try {
    bearnav::bench::load_dataset(folder);
  } catch (const bearnav::Error&) {
  }
  return 0;
}
