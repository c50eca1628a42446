#include "bearnav/view/view_model.hpp"

#include <algorithm>
#include <iomanip>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "bearnav/engine.hpp"
#include "bearnav/error.hpp"

namespace bearnav::view {
namespace {

namespace fs = std::filesystem;

// The rolling plots show this many steps before the one displayed.
constexpr std::size_t kHistory = 400;
// Paths are thinned to about this many points per response.
constexpr std::size_t kPathPoints = 1500;

nlohmann::json point(double x, double y) { return nlohmann::json::array({x, y}); }

std::string encode_jpeg(const cv::Mat& image) {
  if (image.empty()) return {};
  std::vector<uchar> bytes;
  cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, 80});
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

StepView make_step_view(const StepSnapshot& snapshot, int max_width) {
  StepView view;
  double scale = 1.0;
  if (!snapshot.image.empty()) {
    cv::Mat image = snapshot.image;
    if (image.depth() != CV_8U) image.convertTo(image, CV_8U);
    if (image.cols > max_width) {
      scale = static_cast<double>(max_width) / image.cols;
      cv::resize(image, view.image, cv::Size(), scale, scale, cv::INTER_AREA);
    } else {
      view.image = image.clone();
    }
  }
  nlohmann::json& state = view.state;
  state["teaching"] = snapshot.teaching;
  if (snapshot.record) state["telemetry"] = telemetry_json(*snapshot.record);
  state["image"] = view.image.empty()
                       ? nlohmann::json(nullptr)
                       : nlohmann::json{{"width", view.image.cols}, {"height", view.image.rows}};
  nlohmann::json features = nlohmann::json::array();
  if (snapshot.view)
    for (const cv::KeyPoint& keypoint : snapshot.view->keypoints)
      features.push_back(point(keypoint.pt.x * scale, keypoint.pt.y * scale));
  state["features"] = std::move(features);
  if (snapshot.aligned) {
    const VoteResult& vote = snapshot.aligned->vote;
    nlohmann::json matches = nlohmann::json::array();
    for (std::size_t i = 0; i < snapshot.aligned->matches.size(); ++i) {
      const Match& match = snapshot.aligned->matches[i];
      const bool inlier = i < vote.inliers.size() && vote.inliers[i];
      matches.push_back({match.view_point.x * scale, match.view_point.y * scale,
                         match.map_point.x * scale, match.map_point.y * scale, inlier});
    }
    state["matches"] = std::move(matches);
    state["vote"] = {{"conclusive", vote.conclusive},   {"shift_px", vote.shift_px},
                     {"support", vote.support},         {"confidence", vote.confidence},
                     {"scores", vote.scores},           {"origin_px", vote.curve_origin_px},
                     {"step_px", vote.curve_step_px}};
  } else {
    state["matches"] = nlohmann::json::array();
    state["vote"] = nullptr;
  }
  return view;
}

nlohmann::json taught_path_json(const Map& map) {
  nlohmann::json odometry = nlohmann::json::array();
  nlohmann::json ground_truth = nlohmann::json::array();
  // Through local_map(i), which a map opened for a repeat serves from disk: a long route's path
  // is read once here rather than held.
  for (std::size_t i = 0; i < map.local_map_count(); ++i) {
    const std::shared_ptr<const LocalMap> local = map.local_map(i);
    odometry.push_back(point(local->odometry_pose.x, local->odometry_pose.y));
    if (local->ground_truth) ground_truth.push_back(point(local->ground_truth->x, local->ground_truth->y));
  }
  return {{"odometry", std::move(odometry)}, {"ground_truth", std::move(ground_truth)}};
}

ViewModel::ViewModel(bool keep_all_steps) : keep_all_(keep_all_steps) {}

void ViewModel::begin_run(nlohmann::json taught_path, std::string title) {
  std::lock_guard<std::mutex> lock(mutex_);
  taught_ = std::move(taught_path);
  title_ = std::move(title);
  rows_.clear();
  pictures_.clear();
  ended_ = false;
  end_message_.clear();
}

void ViewModel::push(StepView step) {
  Row row{};
  const nlohmann::json& t = step.state.value("telemetry", nlohmann::json::object());
  row.time = t.value("time", 0.0);
  row.shift_px = t.value("shift_px", 0.0);
  row.correction = t.value("correction", 0.0);
  row.step_ms = t.value("step_ms", 0.0);
  row.features = t.value("features", 0);
  row.matches = t.value("matches", 0);
  row.votes = t.value("votes", 0);
  row.conclusive = t.value("conclusive", false);
  if (t.contains("odometry")) {
    row.odometry_x = t["odometry"].value("x", 0.0);
    row.odometry_y = t["odometry"].value("y", 0.0);
  }
  if (t.contains("ground_truth"))
    row.ground_truth = std::make_pair(t["ground_truth"].value("x", 0.0), t["ground_truth"].value("y", 0.0));
  std::lock_guard<std::mutex> lock(mutex_);
  ++frame_;
  rows_.push_back(row);
  if (!keep_all_) pictures_.clear();
  pictures_.push_back({std::move(step.state), std::move(step.image), std::move(step.jpeg)});
}

void ViewModel::finish(std::string message) {
  std::lock_guard<std::mutex> lock(mutex_);
  ended_ = true;
  end_message_ = std::move(message);
}

std::size_t ViewModel::steps() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rows_.size();
}

std::size_t ViewModel::resolve(std::optional<std::size_t> index) const {
  if (rows_.empty()) return 0;
  return index && *index < rows_.size() ? *index : rows_.size() - 1;
}

nlohmann::json ViewModel::state(std::optional<std::size_t> index) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::size_t step = resolve(index);
  nlohmann::json state = {{"frame", keep_all_ ? step + 1 : frame_},
                          {"step", step},
                          {"steps", rows_.size()},
                          {"replay", keep_all_},
                          {"title", title_},
                          {"ended", ended_},
                          {"end_message", end_message_}};
  if (!pictures_.empty()) {
    const Picture& picture = keep_all_ ? pictures_[step] : pictures_.back();
    state["current"] = picture.state;
  } else {
    state["current"] = nullptr;
  }
  nlohmann::json history = {{"time", nlohmann::json::array()},     {"shift_px", nlohmann::json::array()},
                            {"correction", nlohmann::json::array()}, {"features", nlohmann::json::array()},
                            {"matches", nlohmann::json::array()},  {"votes", nlohmann::json::array()},
                            {"step_ms", nlohmann::json::array()}};
  if (!rows_.empty()) {
    const std::size_t first = step + 1 > kHistory ? step + 1 - kHistory : 0;
    for (std::size_t i = first; i <= step; ++i) {
      const Row& row = rows_[i];
      history["time"].push_back(row.time);
      history["shift_px"].push_back(row.conclusive ? nlohmann::json(row.shift_px) : nullptr);
      history["correction"].push_back(row.correction);
      history["features"].push_back(row.features);
      history["matches"].push_back(row.matches);
      history["votes"].push_back(row.votes);
      history["step_ms"].push_back(row.step_ms);
    }
  }
  state["history"] = std::move(history);
  return state;
}

std::string ViewModel::image_jpeg(std::optional<std::size_t> index) const {
  std::unique_lock<std::mutex> lock(mutex_);
  if (pictures_.empty()) return {};
  const Picture& picture = keep_all_ ? pictures_[resolve(index)] : pictures_.back();
  if (picture.jpeg.empty() && !picture.image.empty()) {
    // Encoding outside the lock keeps push() from waiting on a client; the Mat's buffer is
    // shared, never written after push, so the copy stays valid when a newer step replaces it.
    const cv::Mat image = picture.image;
    lock.unlock();
    std::string jpeg = encode_jpeg(image);
    if (keep_all_) {
      lock.lock();
      picture.jpeg = jpeg;
    }
    return jpeg;
  }
  return picture.jpeg;
}

nlohmann::json ViewModel::path(std::optional<std::size_t> index) const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json odometry = nlohmann::json::array();
  nlohmann::json ground_truth = nlohmann::json::array();
  if (!rows_.empty()) {
    const std::size_t last = resolve(index);
    const std::size_t stride = std::max<std::size_t>(1, (last + 1) / kPathPoints);
    for (std::size_t i = 0; i <= last; i += stride) {
      // The last point is always sent, so the robot's marker sits where the robot is.
      const Row& row = rows_[i + stride > last ? last : i];
      odometry.push_back(point(row.odometry_x, row.odometry_y));
      if (row.ground_truth) ground_truth.push_back(point(row.ground_truth->first, row.ground_truth->second));
    }
  }
  return {{"taught", taught_},
          {"travelled", {{"odometry", std::move(odometry)}, {"ground_truth", std::move(ground_truth)}}}};
}

Recorder::Recorder(const fs::path& dir, const nlohmann::json& taught_path) : dir_(dir) {
  std::error_code error;
  fs::create_directories(dir / "images", error);
  if (error) throw Error(dir.string() + ": cannot create the recording folder: " + error.message());
  std::ofstream path(dir / "path.json");
  path << taught_path.dump() << '\n';
  steps_.open(dir / "steps.jsonl");
  if (!path || !steps_) throw Error(dir.string() + ": cannot write the recording");
}

void Recorder::write(const StepView& step) {
  nlohmann::json line = step.state;
  if (!step.image.empty()) {
    std::ostringstream name;
    name << "images/" << std::setw(6) << std::setfill('0') << count_ << ".jpg";
    const std::string jpeg = encode_jpeg(step.image);
    std::ofstream image(dir_ / name.str(), std::ios::binary);
    image.write(jpeg.data(), static_cast<std::streamsize>(jpeg.size()));
    if (!image) throw Error((dir_ / name.str()).string() + ": writing the recording failed (disk full?)");
    line["image_file"] = name.str();
  }
  ++count_;
  steps_ << line.dump() << '\n';
  steps_.flush();
  if (!steps_) throw Error((dir_ / "steps.jsonl").string() + ": writing the recording failed (disk full?)");
}

void load_recording(const fs::path& dir, ViewModel& model, std::optional<nlohmann::json> taught_path) {
  const fs::path steps_file = dir / "steps.jsonl";
  std::ifstream steps(steps_file);
  if (!steps) throw Error(steps_file.string() + ": cannot read (not a folder written by 'bearnav repeat --record'?)");
  if (!taught_path) {
    std::ifstream path(dir / "path.json");
    taught_path = nlohmann::json::parse(path, nullptr, false);
    if (taught_path->is_discarded() || !taught_path->is_object())
      throw Error((dir / "path.json").string() + ": expected the taught path as a JSON object");
  }
  model.begin_run(*taught_path, "replay of " + dir.string());
  std::string text;
  std::size_t line_number = 0;
  while (std::getline(steps, text)) {
    ++line_number;
    if (text.empty()) continue;
    StepView step;
    step.state = nlohmann::json::parse(text, nullptr, false);
    if (step.state.is_discarded() || !step.state.is_object() || !step.state.contains("telemetry"))
      throw Error(steps_file.string() + ":" + std::to_string(line_number) +
                  ": expected a JSON object with a \"telemetry\" field");
    if (step.state.contains("image_file")) {
      const fs::path image_file = dir / step.state["image_file"].get<std::string>();
      std::ifstream image(image_file, std::ios::binary);
      step.jpeg.assign(std::istreambuf_iterator<char>(image), std::istreambuf_iterator<char>());
      if (step.jpeg.empty()) throw Error(image_file.string() + ": cannot read the recorded image");
      step.state.erase("image_file");
    }
    model.push(std::move(step));
  }
  model.finish("recorded run, " + std::to_string(line_number) + " steps");
}

}  // namespace bearnav::view
