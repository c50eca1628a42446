#pragma once
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/map.hpp"
#include "bearnav/observer.hpp"

namespace bearnav::view {

// One step as the page shows it: the telemetry, the vote with its score curve, the matches in the
// coordinates of `image`, and the image itself, downscaled so that a copy costs the loop little.
struct StepView {
  nlohmann::json state;
  cv::Mat image;
  std::string jpeg;  // the image already encoded, as read back from a recording
};
StepView make_step_view(const StepSnapshot& snapshot, int max_width = 320);

// The taught path as the page draws it: {"odometry": [[x, y], ...], "ground_truth": [...]}.
nlohmann::json taught_path_json(const Map& map);

// What the web page reads, shared between the control loop (push) and the server's threads
// (everything else). A live view keeps the pictures of the latest step only; a replay keeps all.
class ViewModel {
 public:
  explicit ViewModel(bool keep_all_steps = false);

  // A new teach or repeat: clears the travelled path and the plots, keeps the frame counter going.
  void begin_run(nlohmann::json taught_path, std::string title);
  void push(StepView step);
  // The run ended; `message` says how.
  void finish(std::string message);

  // Step `index` of the current run, the latest when absent or out of range. The state holds a
  // frame counter that grows with every push, so a client can tell a new step from an old one.
  nlohmann::json state(std::optional<std::size_t> index = std::nullopt) const;
  // JPEG of that step's camera image; empty when it had none.
  std::string image_jpeg(std::optional<std::size_t> index = std::nullopt) const;
  // Taught path and the path travelled up to that step.
  nlohmann::json path(std::optional<std::size_t> index = std::nullopt) const;
  std::size_t steps() const;

 private:
  struct Row {
    double time, shift_px, correction, step_ms;
    int features, matches, votes;
    bool conclusive;
    double odometry_x, odometry_y;
    std::optional<std::pair<double, double>> ground_truth;
  };
  struct Picture {
    nlohmann::json state;
    cv::Mat image;
    mutable std::string jpeg;  // encoded on first request, by a server thread
  };
  std::size_t resolve(std::optional<std::size_t> index) const;

  bool keep_all_;
  mutable std::mutex mutex_;
  std::size_t frame_ = 0;
  std::string title_;
  nlohmann::json taught_ = nlohmann::json::object();
  std::vector<Row> rows_;
  std::vector<Picture> pictures_;  // all steps, or the latest one
  bool ended_ = false;
  std::string end_message_;
};

// `repeat --record DIR`: per-step snapshots in DIR (steps.jsonl with the step states, images/ with
// the downscaled camera images as JPEG, path.json with the taught path) that `bearnav view DIR`
// serves. Writing happens on the loop's thread; each image is a few kilobytes.
class Recorder {
 public:
  Recorder(const std::filesystem::path& dir, const nlohmann::json& taught_path);
  void write(const StepView& step);

 private:
  std::filesystem::path dir_;
  std::ofstream steps_;
  std::size_t count_ = 0;
};

// Loads a recorded run into a replay model; `taught_path` replaces the recorded one when given
// (from --map). Throws Error naming the file on a missing or malformed recording.
void load_recording(const std::filesystem::path& dir, ViewModel& model,
                    std::optional<nlohmann::json> taught_path = std::nullopt);

}  // namespace bearnav::view
