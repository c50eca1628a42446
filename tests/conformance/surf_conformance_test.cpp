// bearnav's SURF against OpenCV contrib 4.6's (xfeatures2d) own output on three images: the same
// keypoints (position, size, response, Laplacian sign, order) and co-located descriptors, so that
// maps made with OpenCV's SURF can be matched by bearnav. Figures are printed for the report.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "bearnav/features.hpp"
#include "reference_data.hpp"
#include "test_support.hpp"

namespace {

using bearnav::test::ReferenceFeatures;

struct Variant {
  const char* suffix;  // of the reference files
  bool upright, extended;
};

const Variant kVariants[] = {
    {"surf", false, false}, {"surf-upright", true, false}, {"surf-extended", false, true}};

// Of ours, the nearest keypoint within 1 px of `reference` whose size is within 10 % of its size;
// -1 when none.
int nearest_match(const cv::KeyPoint& reference, const std::vector<cv::KeyPoint>& ours,
                  const std::multimap<std::pair<int, int>, int>& by_cell) {
  int best = -1;
  double best_distance = 1.0;
  const int cx = cvFloor(reference.pt.x), cy = cvFloor(reference.pt.y);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const auto range = by_cell.equal_range({cx + dx, cy + dy});
      for (auto it = range.first; it != range.second; ++it) {
        const cv::KeyPoint& candidate = ours[it->second];
        const double distance = cv::norm(candidate.pt - reference.pt);
        if (distance <= best_distance &&
            std::abs(candidate.size - reference.size) <= 0.1 * reference.size) {
          best_distance = distance;
          best = it->second;
        }
      }
    }
  return best;
}

double percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<std::size_t>(fraction * values.size()))];
}

void check_variant(const bearnav::test::ReferenceImage& image, const ReferenceFeatures& reference,
                   const Variant& variant, bool exact_windows) {
  auto surf = bearnav::test::build_registry().create_as<bearnav::FeatureFrontend>(
      "surf", bearnav::PluginKind::Feature,
      {{"hessian_threshold", 400}, {"octaves", 4}, {"layers", 3}, {"upright", variant.upright},
       {"extended", variant.extended}, {"exact_windows", exact_windows}});
  std::vector<cv::KeyPoint> ours;
  cv::Mat descriptors;
  surf->detect_and_compute(image.image, ours, descriptors);
  ASSERT_EQ(descriptors.rows, static_cast<int>(ours.size()));
  ASSERT_EQ(descriptors.cols, reference.descriptors.cols);

  for (std::size_t k = 1; k < ours.size(); ++k)
    ASSERT_GE(ours[k - 1].response, ours[k].response) << "not sorted by decreasing response at " << k;

  std::multimap<std::pair<int, int>, int> by_cell;
  for (int k = 0; k < static_cast<int>(ours.size()); ++k)
    by_cell.emplace(std::make_pair(cvFloor(ours[k].pt.x), cvFloor(ours[k].pt.y)), k);

  int located = 0, found = 0, response_off = 0, sign_off = 0;
  std::vector<double> distances, large_distances, angle_errors;
  for (int r = 0; r < static_cast<int>(reference.keypoints.size()); ++r) {
    const cv::KeyPoint& expected = reference.keypoints[r];
    const int k = nearest_match(expected, ours, by_cell);
    if (k < 0) continue;
    ++located;
    const bool response_ok =
        std::abs(ours[k].response - expected.response) <= 0.05 * std::abs(expected.response);
    const bool sign_ok = ours[k].class_id == expected.class_id;
    response_off += !response_ok;
    sign_off += !sign_ok;
    if (!response_ok || !sign_ok) continue;
    ++found;
    distances.push_back(cv::norm(descriptors.row(k), reference.descriptors.row(r), cv::NORM_L2));
    // Windows of 63 px and more (84 upright) are sampled on a pyramid level unless exact_windows
    // is set.
    if (expected.size >= (variant.upright ? 30 : 23)) large_distances.push_back(distances.back());
    const double turn = std::abs(ours[k].angle - expected.angle);
    angle_errors.push_back(std::min(turn, 360.0 - turn));
  }
  const double n = static_cast<double>(reference.keypoints.size());
  const double median = percentile(distances, 0.5);
  std::printf(
      "[surf conformance] %-22s %-13s %-9s reference %4zu ours %4zu  found %5.1f%% (located "
      "%5.1f%%, response >5%% off %d, sign differs %d)  descriptor L2 median %.4f p90 %.4f, "
      "large: %zu, median %.4f p90 %.4f  angle error median %.2f p90 %.2f deg\n",
      image.name.c_str(), variant.suffix, exact_windows ? "exact" : "pyramid",
      reference.keypoints.size(), ours.size(), 100.0 * found / n, 100.0 * located / n,
      response_off, sign_off, median, percentile(distances, 0.9), large_distances.size(),
      percentile(large_distances, 0.5), percentile(large_distances, 0.9),
      percentile(angle_errors, 0.5), percentile(angle_errors, 0.9));
  EXPECT_GE(found, 0.95 * n) << image.name << " " << variant.suffix;
  EXPECT_LT(median, 0.05) << image.name << " " << variant.suffix;
  // Extra keypoints would make the count differ from OpenCV's at the same threshold.
  EXPECT_LE(ours.size(), 1.05 * n) << image.name << " " << variant.suffix;
  if (variant.upright)
    for (const auto& keypoint : ours) ASSERT_EQ(keypoint.angle, 270.0f);
}

void check_all(bool exact_windows) {
  BEARNAV_REQUIRE_OPENCV_REFERENCE(dir);
  for (const auto& image : bearnav::test::reference_images(dir))
    for (const Variant& variant : kVariants) {
      SCOPED_TRACE(image.name + " " + variant.suffix);
      check_variant(image, bearnav::test::read_reference(dir, image.name, variant.suffix), variant,
                    exact_windows);
    }
}

TEST(SurfConformance, MatchesOpenCvOnTheReferenceImages) { check_all(false); }

TEST(SurfConformance, ExactWindowsMatchOpenCvOnTheReferenceImages) { check_all(true); }

}  // namespace
