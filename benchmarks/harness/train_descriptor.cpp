// bearnav-train-descriptor: evolves the comparison pairs of BRIEF on annotated image pairs (GRIEF,
// Krajnik et al., "Image features for visual teach-and-repeat navigation in changing
// environments", RAS 2017). `bearnav train-descriptor ...` runs it.
//
// Each generation describes every keypoint with the current pairs, aligns every training pair as
// the bench does (the config's matcher and voting), and scores the generation by the pairs whose
// heading estimate is within the dataset's tolerance. It then rates every comparison pair by what
// it contributes to the matches: how much more often its bit agrees across a correct match (one
// whose displacement is the annotated shift, within the tolerance) than across an incorrect one;
// the worst are replaced by new random pairs. The best generation is written.
//
// Keypoints are detected once, and each image's box-smoothed intensities (the brief plugin's
// box sums) once, so a generation recomputes only the bits of the replaced pairs.
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "bearnav/brief_pattern.hpp"
#include "bearnav/cli_args.hpp"
#include "bearnav/error.hpp"
#include "bearnav/file_io.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/params.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/plot.hpp"
#include "dataset.hpp"
#include "progress.hpp"

namespace fs = std::filesystem;
using bearnav::brief::IntensityTest;

namespace {

// The published setting: STAR keypoints (OpenCV's defaults) described by BRIEF-256.
constexpr const char* kDefaultConfig =
    R"({"feature": {"detector": "star", "descriptor": {"name": "brief", "params": {"bytes": 32}}}})";

struct Options {
  std::vector<fs::path> datasets;
  fs::path out;
  fs::path plot;
  std::string name;
  int generations = 100;
  std::uint64_t seed = 1;
  int replace = 10;
  std::set<std::string> skipped_places;
  std::optional<fs::path> config;
};

std::uint64_t parse_seed(const std::string& text) {
  std::uint64_t value = 0;
  const bool digits = !text.empty() && text.size() <= 19 &&
                      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!digits) throw bearnav::Error("--seed: expected a non-negative integer, got '" + text + "'");
  for (char c : text) value = value * 10 + static_cast<std::uint64_t>(c - '0');
  return value;
}

bool parse(int argc, char** argv, Options& options) {
  bearnav::cli::Args args(
      "bearnav train-descriptor --dataset DIR [--dataset DIR ...] --out PATTERN.json "
      "[--generations N] [--seed S] [--replace K] [--config F] [--skip-place P ...] "
      "[--plot FILE.png] [--name NAME]",
      "Evolves BRIEF's comparison pairs on the annotated pairs of the datasets (GRIEF): each "
      "generation scores the pattern by the pairs whose heading estimate is within the dataset's "
      "tolerance, rates every comparison pair by how much more often its bit agrees across "
      "correct matches than across incorrect ones and replaces the K worst by random pairs. "
      "Writes the best generation's pattern (for the brief plugin's \"pattern\" parameter) and a "
      "plot of the score per generation. Deterministic for a seed; one thread.");
  args.repeated_option("dataset", "DIR", "a pair set: a folder with dataset.json and pairs.csv")
      .option("out", "PATTERN.json", "the pattern file to write")
      .option("generations", "N", "generations after the initial (BRIEF's default) pattern", "100")
      .option("seed", "S", "seed of the random replacement pairs", "1")
      .option("replace", "K", "comparison pairs replaced per generation", "10")
      .option("config", "F", "a bearnav config: detector, brief's bytes/patch/smoothing, matching "
                             "and voting (default: star + brief, default matching and voting)")
      .repeated_option("skip-place", "P", "leave out the pairs of this place (for held-out tests)")
      .option("plot", "FILE.png", "where to plot the score per generation (default: beside --out)")
      .option("name", "NAME", "the pattern's name (default: --out's file name without .json)");
  if (!args.parse(argc, argv)) return false;
  for (const std::string& folder : args.list("dataset")) options.datasets.emplace_back(folder);
  if (options.datasets.empty())
    throw bearnav::Error("--dataset: expected at least one dataset folder");
  if (!args.has("out")) throw bearnav::Error("--out: expected the pattern file to write");
  options.out = args.get("out");
  options.plot = args.has("plot") ? fs::path(args.get("plot"))
                                  : fs::path(options.out).replace_extension(".png");
  options.name = args.has("name") ? args.get("name") : options.out.stem().string();
  options.generations = args.get_int("generations");
  if (options.generations < 0 || options.generations > 1000000)
    throw bearnav::Error("--generations: expected 0 to 1000000, got '" + args.get("generations") + "'");
  options.seed = parse_seed(args.get("seed"));
  options.replace = args.get_int("replace");
  if (options.replace < 1)
    throw bearnav::Error("--replace: expected a positive integer, got '" + args.get("replace") + "'");
  for (const std::string& place : args.list("skip-place")) options.skipped_places.insert(place);
  if (args.has("config")) options.config = fs::path(args.get("config"));
  return true;
}

// BRIEF's geometry, read from the config's descriptor parameters.
struct BriefGeometry {
  int bytes = 32, patch_size = 48, smoothing_size = 9;
};

BriefGeometry brief_geometry(const bearnav::Config& config, const bearnav::PluginRegistry& registry) {
  const bearnav::PluginSpec spec = config.plugin("/feature/descriptor");
  if (spec.name != "brief")
    throw bearnav::Error(config.origin() + ": /feature/descriptor/name: expected \"brief\" (the "
                         "descriptor whose pattern is trained), got \"" + spec.name + "\"");
  const bearnav::PluginInfo& info = registry.find("brief", bearnav::PluginKind::Feature);
  const bearnav::Params params(bearnav::merge_checked(info.default_params, spec.params, ""),
                               "/feature/descriptor/params");
  return config.annotate([&] {
    return BriefGeometry{params.integer_in("bytes", 16, 64), params.integer_in("patch_size", 8, 128),
                         params.integer_in("smoothing_size", 1, 31)};
  });
}

// One image: its keypoints (those brief keeps), the box sum around every pixel, and the current
// descriptors.
struct TrainingImage {
  bearnav::Features features;
  cv::Mat box_sums;  // CV_32S: the sum of the smoothing box centred on each pixel (0 at the edge)
  std::vector<int> centres;  // per keypoint: its pixel's offset in box_sums
  std::unordered_map<std::uint64_t, int> keypoint_at;  // packed point -> a keypoint index
};

std::uint64_t point_key(const cv::Point2f& p) {
  std::uint32_t x, y;
  std::memcpy(&x, &p.x, 4);
  std::memcpy(&y, &p.y, 4);
  return (std::uint64_t{x} << 32) | y;
}

// The brief plugin's smoothing: a box of smoothing_size, summed from an integral image.
cv::Mat box_sums_of(const cv::Mat& gray, int smoothing_size) {
  cv::Mat integral;
  cv::integral(gray, integral, CV_32S);
  cv::Mat sums(gray.size(), CV_32S, cv::Scalar(0));
  const int h = smoothing_size / 2;
  for (int y = h; y + h < gray.rows; ++y) {
    const int* top = integral.ptr<int>(y - h);
    const int* bottom = integral.ptr<int>(y + h + 1);
    int* row = sums.ptr<int>(y);
    for (int x = h; x + h < gray.cols; ++x)
      row[x] = bottom[x + h + 1] - top[x + h + 1] - bottom[x - h] + top[x - h];
  }
  return sums;
}

// Recomputes bit `bit` of every descriptor of `image` for `test`.
void set_bit(TrainingImage& image, int bit, const IntensityTest& test) {
  const int step = static_cast<int>(image.box_sums.step1());
  const int* sums = image.box_sums.ptr<int>();
  const int a = test.x.y * step + test.x.x;
  const int b = test.y.y * step + test.y.x;
  const std::uint8_t mask = static_cast<std::uint8_t>(1u << (bit % 8));
  for (size_t k = 0; k < image.centres.size(); ++k) {
    std::uint8_t& byte = image.features.descriptors.ptr<std::uint8_t>(static_cast<int>(k))[bit / 8];
    const int* centre = sums + image.centres[k];
    byte = static_cast<std::uint8_t>(centre[a] < centre[b] ? (byte | mask) : (byte & ~mask));
  }
}

struct TrainingPair {
  int map = 0, view = 0;  // indices into the training images
  int shift_px = 0;
  double tolerance_px = 35.0;
  cv::Size size;
};

// The score of one generation, and every comparison pair's rating.
struct Evaluation {
  int correct_pairs = 0;
  long long correct_matches = 0;  // breaks ties between generations
  std::vector<double> rating;     // per bit: P(agree | correct match) - P(agree | incorrect)
  bool better_than(const Evaluation& other) const {
    return correct_pairs != other.correct_pairs ? correct_pairs > other.correct_pairs
                                                : correct_matches > other.correct_matches;
  }
};

Evaluation evaluate(const std::vector<TrainingImage>& images, const std::vector<TrainingPair>& pairs,
                    const bearnav::Aligner& aligner, double max_vertical_px, int bits) {
  std::vector<long long> agree_correct(bits, 0), agree_incorrect(bits, 0);
  long long correct = 0, incorrect = 0;
  Evaluation result;
  const int words = bits / 64;
  for (const TrainingPair& pair : pairs) {
    const TrainingImage& map = images[pair.map];
    const TrainingImage& view = images[pair.view];
    const bearnav::AlignResult aligned = aligner.align(map.features, view.features, pair.size);
    if (aligned.vote.conclusive && std::abs(aligned.vote.shift_px - pair.shift_px) <= pair.tolerance_px)
      ++result.correct_pairs;
    for (const bearnav::Match& match : aligned.matches) {
      const int m = map.keypoint_at.at(point_key(match.map_point));
      const int v = view.keypoint_at.at(point_key(match.view_point));
      const double dx = match.view_point.x - match.map_point.x;
      const double dy = match.view_point.y - match.map_point.y;
      const bool is_correct = std::abs(dx - pair.shift_px) <= pair.tolerance_px &&
                              std::abs(dy) <= max_vertical_px;
      (is_correct ? correct : incorrect) += 1;
      std::vector<long long>& agree = is_correct ? agree_correct : agree_incorrect;
      const auto* a = map.features.descriptors.ptr<std::uint64_t>(m);
      const auto* b = view.features.descriptors.ptr<std::uint64_t>(v);
      for (int w = 0; w < words; ++w)
        for (std::uint64_t same = ~(a[w] ^ b[w]); same; same &= same - 1)
          ++agree[w * 64 + __builtin_ctzll(same)];
    }
  }
  result.correct_matches = correct;
  result.rating.resize(bits);
  for (int k = 0; k < bits; ++k)
    result.rating[k] = (correct ? double(agree_correct[k]) / correct : 0.0) -
                       (incorrect ? double(agree_incorrect[k]) / incorrect : 0.0);
  return result;
}

void write_plot(const fs::path& file, const std::vector<double>& score, const std::vector<double>& best,
                size_t pairs, const std::string& name) {
  bearnav::plot::Series each{"each generation", {}, score, bearnav::plot::Style::LinePoints};
  bearnav::plot::Series kept{"best so far (written)", {}, best, bearnav::plot::Style::Step};
  for (size_t g = 0; g < score.size(); ++g) {
    each.x.push_back(static_cast<double>(g));
    kept.x.push_back(static_cast<double>(g));
  }
  bearnav::plot::Axes axes;
  axes.title = name + ": training pairs with a correct heading (" + std::to_string(pairs) + " pairs)";
  axes.x_label = "generation";
  axes.y_label = "correct heading estimates, % of training pairs";
  bearnav::write_image_atomically(file, bearnav::plot::xy_chart(axes, {each, kept}));
}

int run(int argc, char** argv) {
  Options options;
  if (!parse(argc, argv, options)) return 0;
  const bearnav::Config config =
      options.config ? bearnav::Config::load(*options.config)
                     : bearnav::Config::from_json(nlohmann::json::parse(kDefaultConfig),
                                                  "built-in star+brief config");
  const bearnav::PluginRegistry registry = bearnav::make_registry(config);
  const BriefGeometry geometry = brief_geometry(config, registry);
  const int bits = geometry.bytes * 8;
  const std::shared_ptr<bearnav::FeaturePipeline> pipeline = bearnav::make_pipeline(config, registry);
  const std::shared_ptr<bearnav::VotingStrategy> voting = bearnav::make_voting(config, registry);
  const bearnav::Aligner aligner(nullptr, bearnav::make_matching(config), voting);
  cv::setNumThreads(1);

  // Everything that can be wrong with the input is found before the long part starts.
  std::vector<bearnav::bench::Dataset> datasets;
  for (const fs::path& folder : options.datasets) datasets.push_back(bearnav::bench::load_dataset(folder));
  std::vector<TrainingPair> pairs;
  std::map<std::pair<size_t, int>, int> image_of;  // (dataset, image) -> training image
  std::vector<std::pair<size_t, int>> sources;
  const auto training_image = [&](size_t d, int image) {
    const auto [it, inserted] = image_of.emplace(std::make_pair(d, image), static_cast<int>(sources.size()));
    if (inserted) sources.emplace_back(d, image);
    return it->second;
  };
  std::set<std::string> places_seen;
  std::vector<std::string> trained_on;
  for (size_t d = 0; d < datasets.size(); ++d) {
    std::set<std::string> skipped_here;
    for (const bearnav::bench::ImagePair& p : datasets[d].pairs) {
      places_seen.insert(p.place);
      if (options.skipped_places.count(p.place)) {
        skipped_here.insert(p.place);
        continue;
      }
      const int map = training_image(d, p.map_image);
      const int view = training_image(d, p.view_image);
      pairs.push_back({map, view, p.shift_px, datasets[d].tolerance_px,
                       datasets[d].images[p.view_image].size()});
    }
    std::string label = datasets[d].name;
    for (const std::string& place : skipped_here) label += (place == *skipped_here.begin() ? " without " : ", ") + place;
    trained_on.push_back(label);
  }
  for (const std::string& place : options.skipped_places)
    if (!places_seen.count(place))
      throw bearnav::Error("--skip-place: no pair of the datasets is at place '" + place + "'");
  if (pairs.empty()) throw bearnav::Error("--dataset: no pairs left to train on");

  // A pattern point may lie anywhere in the patch; brief drops keypoints nearer the border than
  // its radius plus the box, so every box sum read below is inside the image.
  std::fprintf(stderr, "bearnav train-descriptor: %zu pairs, %zu images; detecting keypoints\n",
               pairs.size(), sources.size());
  std::vector<IntensityTest> pattern =
      bearnav::brief::gaussian_test_pattern(bits, geometry.patch_size);
  std::vector<TrainingImage> images(sources.size());
  size_t keypoints = 0;
  for (size_t i = 0; i < sources.size(); ++i) {
    const cv::Mat& gray = datasets[sources[i].first].images[sources[i].second];
    pipeline->reset();
    TrainingImage& image = images[i];
    image.features = pipeline->extract(gray);
    image.box_sums = box_sums_of(gray, geometry.smoothing_size);
    const int step = static_cast<int>(image.box_sums.step1());
    for (size_t k = 0; k < image.features.keypoints.size(); ++k) {
      const cv::Point2f& p = image.features.keypoints[k].pt;
      image.centres.push_back(cvRound(p.y) * step + cvRound(p.x));
      image.keypoint_at.emplace(point_key(p), static_cast<int>(k));
    }
    keypoints += image.features.keypoints.size();
    image.features.descriptors = cv::Mat::zeros(static_cast<int>(image.centres.size()), geometry.bytes, CV_8U);
    for (int bit = 0; bit < bits; ++bit) set_bit(image, bit, pattern[bit]);
  }
  std::fprintf(stderr, "bearnav train-descriptor: %.0f keypoints per image; %d generations of %d "
               "replaced pairs, seed %llu\n", double(keypoints) / images.size(), options.generations,
               options.replace, static_cast<unsigned long long>(options.seed));

  bearnav::SplitMix64 random(options.seed);
  std::vector<double> score, best_score;
  Evaluation best;
  best.correct_pairs = -1;
  std::vector<IntensityTest> best_pattern = pattern;
  int best_generation = 0;
  const double max_vertical = voting->max_vertical_displacement();
  const auto percent = [&](int correct) { return 100.0 * correct / pairs.size(); };
  bearnav::bench::Progress progress(static_cast<size_t>(options.generations) + 1);
  for (int generation = 0;; ++generation) {
    const Evaluation now = evaluate(images, pairs, aligner, max_vertical, bits);
    if (now.better_than(best)) {
      best = now;
      best_pattern = pattern;
      best_generation = generation;
    }
    score.push_back(percent(now.correct_pairs));
    best_score.push_back(percent(best.correct_pairs));
    char note[96];
    std::snprintf(note, sizeof(note), "generation %d: %.1f %% correct, best %.1f %% (generation %d)",
                  generation, score.back(), best_score.back(), best_generation);
    progress.note(note);
    progress.step();
    if (generation == options.generations) break;
    // The worst rated pairs (the lower index first among equals) give way to random ones that
    // the pattern does not hold yet.
    std::vector<int> order(bits);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return now.rating[a] < now.rating[b]; });
    for (int r = 0; r < std::min(options.replace, bits); ++r) {
      IntensityTest fresh;
      do fresh = bearnav::brief::random_test(random, geometry.patch_size);
      while (std::find(pattern.begin(), pattern.end(), fresh) != pattern.end());
      pattern[order[r]] = fresh;
      for (TrainingImage& image : images) set_bit(image, order[r], fresh);
    }
  }

  bearnav::brief::PatternFile file;
  file.name = options.name;
  file.bytes = geometry.bytes;
  file.pairs = best_pattern;
  file.trained_on = trained_on;
  file.seed = options.seed;
  file.generations = options.generations;
  for (const fs::path& written : {options.out, options.plot}) {
    std::error_code ec;
    if (written.has_parent_path()) fs::create_directories(written.parent_path(), ec);
  }
  bearnav::write_file_atomically(options.out, bearnav::brief::pattern_json(file));
  write_plot(options.plot, score, best_score, pairs.size(), options.name);
  std::printf("initial (default BRIEF) pattern: %d of %zu training pairs correct (%.2f %% errors)\n",
              static_cast<int>(std::lround(score.front() * pairs.size() / 100.0)), pairs.size(),
              100.0 - score.front());
  std::printf("best: generation %d, %d of %zu training pairs correct (%.2f %% errors on the "
              "training pairs; not a held-out figure)\n",
              best_generation, best.correct_pairs, pairs.size(), 100.0 - percent(best.correct_pairs));
  std::printf("pattern %s (content %s) written to %s, plot %s\n", file.name.c_str(),
              bearnav::brief::pattern_hash(file.pairs).c_str(), options.out.string().c_str(),
              options.plot.string().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return bearnav::cli::run_command("bearnav train-descriptor", [&] { return run(argc, argv); });
}
