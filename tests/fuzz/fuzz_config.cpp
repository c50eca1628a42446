// The config loader: any bytes as a config file, then everything teach, repeat and align read from
// it, plugin parameters included (against the plugins of this build). A bad config must be an Error.
#include <cstdint>

#include "bearnav/config.hpp"
#include "bearnav/engine.hpp"
#include "bearnav/pipeline.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bearnav::PluginRegistry registry({BEARNAV_FUZZ_PLUGIN_DIR});
  const auto file = bearnav::fuzz::scratch() / "config.json";
  bearnav::fuzz::write_file(file, data, size);
  try {
    const bearnav::Config config = bearnav::Config::load(file);
    bearnav::teach_settings(config);
    bearnav::repeat_settings(config);
    bearnav::make_aligner(config, registry);
  } catch (const bearnav::Error&) {
  }
  return 0;
}
