// Render time of the simulated camera: the closed-loop demo renders one frame per control step,
// so this bounds how much of its budget the simulator takes. Prints milliseconds per frame.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "sim_backend.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Timing {
  double median_ms;
  double max_ms;
};

Timing render_along_path(const nlohmann::json& overrides, int frames) {
  nlohmann::json params = nlohmann::json::parse(bearnav::sim::kDefaultParams);
  params.merge_patch(overrides);
  bearnav::sim::SimBackend backend(params);
  const auto path = bearnav::sim::sample_path(backend.path().segments, 0.02);
  bearnav::sim::Renderer renderer(backend.world(), backend.camera(), backend.appearance(), 1);
  std::vector<double> times;
  for (int i = 0; i < frames; ++i) {
    const auto start = Clock::now();
    const cv::Mat image = renderer.render(path[i % path.size()]);
    times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::sort(times.begin(), times.end());
  return {times[times.size() / 2], times.back()};
}

// A teach-like loop through the plugin's interface: operator, command, advance, frame.
double backend_step_ms(int steps) {
  bearnav::sim::SimBackend backend(nlohmann::json::parse(bearnav::sim::kDefaultParams));
  const auto start = Clock::now();
  for (int i = 0; i < steps; ++i) {
    backend.command_velocity(backend.operator_command()->velocity);
    backend.advance(0.1);
    const cv::Mat image = backend.camera_image();
  }
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count() / steps;
}

}  // namespace

int main() {
  const int frames = 500;
  std::printf("sim camera render, %d frames along the oval, 320x240, default world\n", frames);
  const struct {
    const char* name;
    nlohmann::json overrides;
  } cases[] = {
      {"day", nlohmann::json::object()},
      {"day, noise 8, blur 1.5", {{"appearance", {{"noise", 8.0}, {"blur", 1.5}}}}},
      {"night", {{"appearance", {{"night", true}}}}},
      {"640x480", {{"camera", {{"width", 640}, {"height", 480}}}}},
  };
  for (const auto& c : cases) {
    const Timing timing = render_along_path(c.overrides, frames);
    std::printf("  %-24s median %.2f ms/frame, max %.2f ms\n", c.name, timing.median_ms,
                timing.max_ms);
  }
  std::printf("  backend step (operator + advance 0.1 s + frame): %.2f ms\n", backend_step_ms(frames));
  return 0;
}
