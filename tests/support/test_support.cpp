#include "test_support.hpp"

#include "bearnav/engine.hpp"

#include <array>
#include <atomic>
#include <cstdio>
#include <sys/wait.h>
#include <unistd.h>

namespace bearnav::test {

std::filesystem::path shared_datasets_dir() {
  std::filesystem::path dir = std::filesystem::path(BEARNAV_SHARED_DIR) / "datasets";
  return std::filesystem::is_directory(dir) ? dir : std::filesystem::path();
}

std::filesystem::path shared_reference_dir(const std::string& name) {
  std::filesystem::path dir = std::filesystem::path(BEARNAV_SHARED_DIR) / "reference" / name;
  return std::filesystem::is_directory(dir) ? dir : std::filesystem::path();
}

const PluginRegistry& build_registry() {
  static const PluginRegistry registry({BEARNAV_TEST_PLUGIN_DIR});
  return registry;
}

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("bearnav-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

int run_command(const std::string& command, std::string* output) {
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buffer{};
  std::string text;
  size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) text.append(buffer.data(), n);
  int status = ::pclose(pipe);
  if (output) *output = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::filesystem::path bin_dir() { return BEARNAV_BIN_DIR; }
std::filesystem::path source_dir() { return BEARNAV_SOURCE_DIR; }

Map teach_sim_oval(const std::filesystem::path& dir) {
  teach_from_config(Config::load(source_dir() / "configs/sim-oval.json"), build_registry(),
                    dir / "map");
  return Map::load(dir / "map");
}

}  // namespace bearnav::test
