#include "bearnav/matcher.hpp"

#include <cmath>
#include <cstdlib>
#include <opencv2/core/hal/hal.hpp>
#include <opencv2/features2d.hpp>

#include "bearnav/error.hpp"
#include "binary_index.hpp"

namespace bearnav {
namespace {

constexpr const char* kOpenCvPath = "opencv";

const char* norm_name(int norm) { return norm == cv::NORM_HAMMING ? "Hamming" : "L2"; }

// The nearest and second nearest train features of one query; index -1 where there are fewer.
struct NearestTwo {
  int index[2] = {-1, -1};
  float distance[2] = {0.f, 0.f};
};

std::vector<float> ys_of(const Features& features) {
  std::vector<float> ys;
  ys.reserve(features.keypoints.size());
  for (const auto& k : features.keypoints) ys.push_back(k.pt.y);
  return ys;
}

// Both directions measure the displacement as the voting does: view y minus map y, in float.
bool within(float view_y, float map_y, double limit) { return std::abs(view_y - map_y) <= limit; }

// The train in the kernel's layout (sorted by y when a limit prunes it), the queries one after
// another.
struct Prepared {
  std::vector<float> query_y;
  matching::Train candidates;
  matching::Train rows;
};

Prepared prepare(const Features& train, const Features& queries, double limit,
                 const matching::Kernel& kernel) {
  const int bytes = static_cast<int>(train.descriptors.cols * train.descriptors.elemSize());
  const std::vector<float> train_y = ys_of(train);
  Prepared p{ys_of(queries), {}, {}};
  p.candidates =
      matching::make_train(train.descriptors.data, train.descriptors.rows, bytes,
                           train.descriptors.step, train_y.data(), !std::isinf(limit), kernel.lanes);
  p.rows = matching::make_train(queries.descriptors.data, queries.descriptors.rows, bytes,
                                queries.descriptors.step, p.query_y.data(), false, 1);
  return p;
}

std::vector<NearestTwo> nearest_kernel(const Features& train, const Features& queries,
                                       bool train_is_map, double limit,
                                       const matching::Kernel& kernel) {
  const auto [query_y, candidates, rows] = prepare(train, queries, limit, kernel);
  const uint32_t index_mask = (1u << candidates.index_bits) - 1;
  std::vector<NearestTwo> nearest(queries.descriptors.rows);
  for (int q = 0; q < queries.descriptors.rows; ++q) {
    int begin, end;
    matching::window(candidates, query_y[q], limit, train_is_map, begin, end);
    uint32_t keys[2];
    kernel.nearest_two(rows.data.data() + static_cast<size_t>(q) * rows.words, candidates, begin,
                       end, keys);
    for (int k = 0; k < 2; ++k) {
      if (keys[k] == matching::kNoKey) break;
      nearest[q].index[k] = static_cast<int>(keys[k] & index_mask);
      nearest[q].distance[k] = static_cast<float>(keys[k] >> candidates.index_bits);
    }
  }
  return nearest;
}

// Float descriptors: the kernel's fast distances pick the few candidates that can be among the two
// nearest, which are then measured with OpenCV's own function (what cv::BFMatcher computes, bit
// for bit), so distances and ties are BFMatcher's.
std::vector<NearestTwo> nearest_l2(const Features& train, const Features& queries,
                                   bool train_is_map, double limit,
                                   const matching::Kernel& kernel) {
  const int dims = train.descriptors.cols;
  const auto [query_y, candidates, rows] = prepare(train, queries, limit, kernel);
  // A sum of n non-negative rounded squares is within a relative (n + 2) 2^-24 of the exact one,
  // whatever the order; the margin covers both sums twice over, and the rounding of the root.
  const float slack = 8.f * (dims + 4) * 0x1p-24f + 0x1p-20f;
  std::vector<float> fast(candidates.count);
  std::vector<NearestTwo> nearest(queries.descriptors.rows);
  for (int q = 0; q < queries.descriptors.rows; ++q) {
    int begin, end;
    matching::window(candidates, query_y[q], limit, train_is_map, begin, end);
    kernel.squared_l2(rows.data.data() + static_cast<size_t>(q) * rows.words, candidates, begin,
                      end, fast.data());
    float first = INFINITY, second = INFINITY;
    for (int i = 0; i < end - begin; ++i) {
      if (!(fast[i] < second)) continue;  // nearly always, once the first few are seen
      second = fast[i] < first ? first : fast[i];
      first = std::min(first, fast[i]);
    }
    const float threshold = second * (1.f + slack) / (1.f - slack) + 1e-30f;
    NearestTwo& n = nearest[q];
    const float* query = queries.descriptors.ptr<float>(q);
    for (int p = begin; p < end; ++p) {
      if (!(fast[p - begin] <= threshold)) continue;
      const int index = static_cast<int>(candidates.order[p]);
      const float d = std::sqrt(cv::hal::normL2Sqr_(query, train.descriptors.ptr<float>(index), dims));
      auto before = [&](int k) {
        return n.index[k] < 0 || d < n.distance[k] || (d == n.distance[k] && index < n.index[k]);
      };
      if (before(0)) {
        n.index[1] = n.index[0];
        n.distance[1] = n.distance[0];
        n.index[0] = index;
        n.distance[0] = d;
      } else if (before(1)) {
        n.index[1] = index;
        n.distance[1] = d;
      }
    }
  }
  return nearest;
}

std::vector<NearestTwo> nearest_opencv(const Features& train, const Features& queries,
                                       bool train_is_map, double limit, int k, int norm) {
  cv::Mat mask;
  if (!std::isinf(limit)) {
    mask.create(queries.descriptors.rows, train.descriptors.rows, CV_8U);
    for (int q = 0; q < mask.rows; ++q) {
      const float qy = queries.keypoints[q].pt.y;
      for (int t = 0; t < mask.cols; ++t) {
        const float ty = train.keypoints[t].pt.y;
        mask.at<uchar>(q, t) = train_is_map ? within(qy, ty, limit) : within(ty, qy, limit);
      }
    }
  }
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(norm).knnMatch(queries.descriptors, train.descriptors, knn, k, mask);
  std::vector<NearestTwo> nearest(queries.descriptors.rows);
  for (const auto& candidates : knn)
    for (size_t c = 0; c < candidates.size() && c < 2; ++c) {
      nearest[candidates[c].queryIdx].index[c] = candidates[c].trainIdx;
      nearest[candidates[c].queryIdx].distance[c] = candidates[c].distance;
    }
  return nearest;
}

// The kernel named `path`, or null for cv::BFMatcher.
const matching::Kernel* kernel_named(const std::string& path) {
  if (path == kOpenCvPath) return nullptr;
  for (const auto& kernel : matching::compiled_kernels())
    if (kernel.name == path && matching::cpu_supports(kernel)) return &kernel;
  std::string valid;
  for (const auto& p : match_paths()) valid += (valid.empty() ? "" : ", ") + p;
  throw Error("no matcher path '" + path + "' on this CPU; available: " + valid);
}

}  // namespace

std::vector<std::string> match_paths() {
  std::vector<std::string> paths;
  for (const auto& kernel : matching::compiled_kernels())
    if (matching::cpu_supports(kernel)) paths.emplace_back(kernel.name);
  paths.emplace_back(kOpenCvPath);
  return paths;
}

std::string default_match_path() {
  static const std::string path = [] {
    const char* chosen = std::getenv("BEARNAV_MATCH_PATH");
    if (!chosen || !*chosen) return match_paths().front();
    try {
      kernel_named(chosen);
    } catch (const Error& e) {
      throw Error(std::string("BEARNAV_MATCH_PATH: ") + e.what());
    }
    return std::string(chosen);
  }();
  return path;
}

std::vector<Match> match_features(const Features& map, const Features& view,
                                  const MatchingParams& params) {
  return match_features_on(default_match_path(), map, view, params);
}

std::vector<Match> match_features_on(const std::string& path, const Features& map,
                                     const Features& view, const MatchingParams& params) {
  const matching::Kernel* kernel = kernel_named(path);
  if (map.keypoints.empty() || view.keypoints.empty()) return {};
  if (map.info.norm != view.info.norm || map.descriptors.type() != view.descriptors.type() ||
      map.descriptors.cols != view.descriptors.cols)
    throw Error(std::string("cannot match ") + norm_name(map.info.norm) + " descriptors of " +
                std::to_string(map.descriptors.cols) + " elements against " +
                norm_name(view.info.norm) + " descriptors of " +
                std::to_string(view.descriptors.cols) + " elements");
  const int cols = map.descriptors.cols;
  const int largest = std::max(map.descriptors.rows, view.descriptors.rows);
  const bool binary = map.info.norm == cv::NORM_HAMMING && map.descriptors.type() == CV_8U &&
                      matching::keys_fit(largest, cols);
  const bool real = map.info.norm == cv::NORM_L2 && map.descriptors.type() == CV_32F &&
                    cols * 4 <= matching::kMaxBytes && kernel && kernel->squared_l2;
  if (!binary && !real) kernel = nullptr;
  const double limit = params.max_vertical_px;
  auto nearest = [&](const Features& train, const Features& queries, bool train_is_map, int k) {
    if (!kernel) return nearest_opencv(train, queries, train_is_map, limit, k, map.info.norm);
    return binary ? nearest_kernel(train, queries, train_is_map, limit, *kernel)
                  : nearest_l2(train, queries, train_is_map, limit, *kernel);
  };
  // query: the current view, train: the map, so every view feature votes at most once
  const std::vector<NearestTwo> forward = nearest(map, view, true, params.ratio < 1.0 ? 2 : 1);
  std::vector<NearestTwo> backward;
  if (params.cross_check) backward = nearest(view, map, false, 1);

  std::vector<Match> matches;
  for (size_t v = 0; v < forward.size(); ++v) {
    const NearestTwo& n = forward[v];
    if (n.index[0] < 0) continue;
    if (params.ratio < 1.0 && n.index[1] >= 0 && !(n.distance[0] < params.ratio * n.distance[1]))
      continue;
    if (params.cross_check && backward[n.index[0]].index[0] != static_cast<int>(v)) continue;
    matches.push_back({map.keypoints[n.index[0]].pt, view.keypoints[v].pt, n.distance[0]});
  }
  return matches;
}

}  // namespace bearnav
