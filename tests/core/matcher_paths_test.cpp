// Every path of the matcher against cv::BFMatcher, used here directly as the reference, and
// against the scalar path: the same pairs, ties included, in every mode the matcher has.
#include <opencv2/features2d.hpp>

#include "bearnav/config.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/matcher.hpp"
#include "bearnav/synthetic.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

constexpr double kNoLimit = std::numeric_limits<double>::infinity();

// What cv::BFMatcher itself gives, written from the matcher's documented contract: knnMatch of
// the view against the map under a mask of the vertical limit, Lowe's test on the two nearest,
// cross-check by the map's own nearest view feature under the transposed mask.
std::vector<Match> reference(const Features& map, const Features& view, const MatchingParams& p) {
  cv::Mat mask;
  if (!std::isinf(p.max_vertical_px)) {
    mask = cv::Mat::zeros(static_cast<int>(view.keypoints.size()),
                          static_cast<int>(map.keypoints.size()), CV_8U);
    for (int v = 0; v < mask.rows; ++v)
      for (int m = 0; m < mask.cols; ++m)
        mask.at<uchar>(v, m) =
            std::abs(view.keypoints[v].pt.y - map.keypoints[m].pt.y) <= p.max_vertical_px;
  }
  cv::BFMatcher matcher(map.info.norm);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(view.descriptors, map.descriptors, knn, 2, mask);
  std::vector<std::vector<cv::DMatch>> back;
  if (p.cross_check)
    matcher.knnMatch(map.descriptors, view.descriptors, back, 1, mask.empty() ? mask : mask.t());
  std::vector<Match> matches;
  for (const auto& c : knn) {
    if (c.empty()) continue;
    if (p.ratio < 1.0 && c.size() > 1 && !(c[0].distance < p.ratio * c[1].distance)) continue;
    if (p.cross_check && (back[c[0].trainIdx].empty() || back[c[0].trainIdx][0].trainIdx != c[0].queryIdx))
      continue;
    matches.push_back({map.keypoints[c[0].trainIdx].pt, view.keypoints[c[0].queryIdx].pt,
                       c[0].distance});
  }
  return matches;
}

// Keypoints at distinct positions, so that equal points mean equal indices.
Features random_features(int count, int bytes, int seed, int distinct_values) {
  cv::RNG rng(seed);
  Features f;
  f.info = {cv::NORM_HAMMING, CV_8U, bytes};
  f.descriptors.create(count, bytes, CV_8U);
  if (distinct_values > 0) {
    // few distinct rows: most distances tie, so the lower-index rule decides
    cv::Mat palette(distinct_values, bytes, CV_8U);
    rng.fill(palette, cv::RNG::UNIFORM, 0, 256);
    for (int i = 0; i < count; ++i) palette.row(rng.uniform(0, distinct_values)).copyTo(f.descriptors.row(i));
  } else {
    rng.fill(f.descriptors, cv::RNG::UNIFORM, 0, 256);
  }
  for (int i = 0; i < count; ++i)
    f.keypoints.emplace_back(cv::Point2f(i + 0.25f, std::floor(rng.uniform(0.f, 480.f))), 7.f);
  return f;
}

std::vector<MatchingParams> all_modes() {
  std::vector<MatchingParams> modes;
  for (double ratio : {1.0, 0.8})
    for (bool cross : {false, true})
      for (double limit : {kNoLimit, 40.0, 0.0}) {
        MatchingParams mode;
        mode.ratio = ratio;
        mode.cross_check = cross;
        mode.max_vertical_px = limit;
        modes.push_back(mode);
      }
  return modes;
}

void expect_same(const std::vector<Match>& expected, const std::vector<Match>& got,
                 const std::string& what) {
  ASSERT_EQ(expected.size(), got.size()) << what;
  for (size_t i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(expected[i].map_point, got[i].map_point) << what << ", match " << i;
    ASSERT_EQ(expected[i].view_point, got[i].view_point) << what << ", match " << i;
    ASSERT_EQ(expected[i].distance, got[i].distance) << what << ", match " << i;
  }
}

void expect_all_paths_agree(const Features& map, const Features& view, const std::string& what) {
  for (const MatchingParams& mode : all_modes()) {
    const std::string label = what + ", ratio " + std::to_string(mode.ratio) + ", cross-check " +
                              std::to_string(mode.cross_check) + ", limit " +
                              std::to_string(mode.max_vertical_px);
    const std::vector<Match> expected = reference(map, view, mode);
    const std::vector<Match> scalar = match_features_on("scalar", map, view, mode);
    expect_same(expected, scalar, label + ", scalar");
    for (const std::string& path : match_paths())
      expect_same(scalar, match_features_on(path, map, view, mode), label + ", " + path);
  }
}

TEST(MatcherPaths, ListsTheVectorPathsThisCpuHasThenScalarThenOpenCv) {
  const std::vector<std::string> paths = match_paths();
  ASSERT_GE(paths.size(), 2u);
  EXPECT_EQ(paths.back(), "opencv");
  EXPECT_EQ(paths[paths.size() - 2], "scalar");
#if defined(__x86_64__)
  EXPECT_EQ(std::find(paths.begin(), paths.end(), "avx2") != paths.end(),
            __builtin_cpu_supports("avx2") != 0);
  EXPECT_EQ(std::find(paths.begin(), paths.end(), "avx512") != paths.end(),
            __builtin_cpu_supports("avx512vpopcntdq") && __builtin_cpu_supports("avx512f"));
#endif
  std::printf("matcher paths on this CPU:");
  for (const auto& p : paths) std::printf(" %s", p.c_str());
  std::printf(" (default %s)\n", default_match_path().c_str());
}

TEST(MatcherPaths, UnknownPathIsRefusedWithTheValidOnes) {
  const Features f = random_features(3, 32, 1, 0);
  try {
    match_features_on("sse9", f, f, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no matcher path 'sse9' on this CPU; available: "),
              std::string::npos);
  }
}

// Lengths the shipped descriptors have (16, 32, 64 bytes), ones that need padding, and one over
// the kernels' 512 bytes; counts that do not fill the last block of 16, 8 or 4.
TEST(MatcherPaths, RandomDescriptorsMatchBFMatcherOnEveryPath) {
  int seed = 10;
  for (int bytes : {16, 32, 64, 20, 3, 120, 512, 600})
    for (auto [map_count, view_count] : {std::pair{1, 1}, {7, 19}, {333, 250}}) {
      const Features map = random_features(map_count, bytes, ++seed, 0);
      const Features view = random_features(view_count, bytes, ++seed, 0);
      expect_all_paths_agree(map, view, std::to_string(bytes) + " bytes, " +
                                            std::to_string(map_count) + " vs " +
                                            std::to_string(view_count));
    }
}

TEST(MatcherPaths, TiesGoToTheLowestIndexOnEveryPath) {
  for (int distinct : {1, 3, 20}) {
    const Features map = random_features(400, 32, 100 + distinct, distinct);
    const Features view = random_features(300, 32, 200 + distinct, distinct);
    expect_all_paths_agree(map, view, std::to_string(distinct) + " distinct descriptors");
  }
}

// Real descriptors: the built-in pair, and a seasonal pair from the shared sets when present.
void expect_real_pair_agrees(const cv::Mat& map_image, const cv::Mat& view_image,
                             const std::string& what) {
  for (const char* frontend : {"agast+brief", "orb"}) {
    const bool brief = std::string(frontend) == "agast+brief";
    const Config config = Config::from_json(
        {{"feature",
          {{"detector", {{"name", brief ? "agast" : "orb"}, {"params", {{"max_features", 1600}}}}},
           {"descriptor", brief ? "brief" : "orb"}}}},
        "test config");
    const auto pipeline = make_pipeline(config, test::build_registry());
    const Features map = pipeline->extract(map_image);
    const Features view = pipeline->extract(view_image);
    ASSERT_GT(map.keypoints.size(), 500u);
    expect_all_paths_agree(map, view, what + ", " + frontend);
  }
}

TEST(MatcherPaths, RealDescriptorsOfTheBuiltInPairMatchBFMatcherOnEveryPath) {
  const SyntheticPair pair = synthetic_pair({640, 480}, 31, 5);
  expect_real_pair_agrees(pair.map, pair.view, "built-in pair");
}

TEST(MatcherPaths, RealDescriptorsOfASeasonalPairMatchBFMatcherOnEveryPath) {
  BEARNAV_REQUIRE_SHARED_DATA();
  const auto images = test::shared_datasets_dir() / "michigan/images/p01";
  expect_real_pair_agrees(read_gray_image(images / "m01.png"), read_gray_image(images / "m06.png"),
                          "michigan p01 m01/m06");
}

// SURF's 64 and 128 values, an odd length, and rows repeated so that distances tie exactly.
TEST(MatcherPaths, FloatDescriptorsMatchBFMatcherOnEveryPath) {
  cv::RNG rng(3);
  for (int dims : {64, 128, 7})
    for (int distinct : {0, 4}) {
      cv::Mat palette(std::max(distinct, 1), dims, CV_32F);
      rng.fill(palette, cv::RNG::NORMAL, 0, 1);
      Features map, view;
      for (Features* f : {&map, &view}) {
        f->info = {cv::NORM_L2, CV_32F, dims};
        const int count = f == &map ? 211 : 150;
        f->descriptors.create(count, dims, CV_32F);
        rng.fill(f->descriptors, cv::RNG::NORMAL, 0, 1);
        for (int i = 0; distinct && i < count; ++i)
          palette.row(rng.uniform(0, distinct)).copyTo(f->descriptors.row(i));
        for (int i = 0; i < count; ++i)
          f->keypoints.emplace_back(cv::Point2f(i, std::floor(rng.uniform(0.f, 300.f))), 7.f);
      }
      expect_all_paths_agree(map, view, std::to_string(dims) + " floats, " +
                                            std::to_string(distinct) + " distinct");
    }
}

TEST(MatcherPaths, RealSurfDescriptorsMatchBFMatcherOnEveryPath) {
  const SyntheticPair pair = synthetic_pair({640, 480}, 31, 5);
  for (bool upright : {true, false}) {
    const Config config = Config::from_json(
        {{"feature", {{"detector", {{"name", "surf"}, {"params", {{"max_features", 1600},
                                                                   {"upright", upright}}}}}}}},
        "test config");
    const auto pipeline = make_pipeline(config, test::build_registry());
    const Features map = pipeline->extract(pair.map);
    const Features view = pipeline->extract(pair.view);
    ASSERT_GT(map.keypoints.size(), 300u);
    ASSERT_EQ(map.descriptors.type(), CV_32F);
    expect_all_paths_agree(map, view, upright ? "upright surf" : "surf");
  }
}

}  // namespace
}  // namespace bearnav
