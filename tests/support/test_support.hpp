#pragma once
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "bearnav/map.hpp"
#include "bearnav/registry.hpp"

namespace bearnav::test {

// ../shared/datasets, or empty when the recorded data is not beside this checkout.
std::filesystem::path shared_datasets_dir();

// ../shared/reference/<name> (reference outputs of other implementations), or empty when absent.
std::filesystem::path shared_reference_dir(const std::string& name);

// A registry over the plugins of this build tree only.
const PluginRegistry& build_registry();

// A fresh folder under the test temp dir, removed when the returned object goes away.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Runs a command line through the shell; returns its exit status and fills `output` with stdout
// and stderr together.
int run_command(const std::string& command, std::string* output);

std::filesystem::path bin_dir();
std::filesystem::path source_dir();

// The oval of configs/sim-oval.json taught on the simulator into dir/map, loaded.
Map teach_sim_oval(const std::filesystem::path& dir);

}  // namespace bearnav::test

// Skips the current test, naming what is missing, when the shared datasets are not there.
#define BEARNAV_REQUIRE_SHARED_DATA()                                                        \
  do {                                                                                       \
    if (::bearnav::test::shared_datasets_dir().empty())                                      \
      GTEST_SKIP() << "../shared/datasets not found beside the checkout; skipping test on "  \
                      "recorded data";                                                       \
  } while (0)
