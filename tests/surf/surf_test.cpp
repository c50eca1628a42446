// Measured quality of the SURF plugin: repeatability (Mikolajczyk-style region overlap) and
// descriptor matching under known transformations, exactness of upright SURF under shifts, and
// behaviour on bad input. Figures are printed so that the report can quote them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <set>

#include "bearnav/adaptive_threshold.hpp"
#include "bearnav/error.hpp"
#include "bearnav/features.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/synthetic.hpp"
#include "test_support.hpp"

namespace {

using bearnav::FeatureFrontend;

std::shared_ptr<FeatureFrontend> make_surf(const nlohmann::json& params = nlohmann::json::object()) {
  return bearnav::test::build_registry().create_as<FeatureFrontend>(
      "surf", bearnav::PluginKind::Feature, params);
}

struct Features {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

Features extract(FeatureFrontend& surf, const cv::Mat& image) {
  Features f;
  surf.detect_and_compute(image, f.keypoints, f.descriptors);
  return f;
}

// A known transformation from image A to image B: a 2x3 affine matrix (a similarity here).
struct Transform {
  std::string name;
  cv::Mat image_b;
  cv::Matx23d a_to_b;
};

cv::Point2d apply(const cv::Matx23d& m, cv::Point2d p) {
  return {m(0, 0) * p.x + m(0, 1) * p.y + m(0, 2), m(1, 0) * p.x + m(1, 1) * p.y + m(1, 2)};
}

double scale_of(const cv::Matx23d& m) { return std::sqrt(std::abs(m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0))); }

cv::Matx23d inverse(const cv::Matx23d& m) {
  cv::Matx23d inv;
  cv::invertAffineTransform(m, inv);
  return inv;
}

// Overlap error of two circles (1 - intersection / union), the criterion of Mikolajczyk et al.
// for regions; the region of a keypoint is the disc its filter covers.
double overlap_error(cv::Point2d c1, double r1, cv::Point2d c2, double r2) {
  const double d = cv::norm(c1 - c2);
  const double a1 = CV_PI * r1 * r1, a2 = CV_PI * r2 * r2;
  double intersection = 0.0;
  if (d >= r1 + r2) {
    intersection = 0.0;
  } else if (d <= std::abs(r1 - r2)) {
    intersection = std::min(a1, a2);
  } else {
    const double alpha = std::acos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1));
    const double beta = std::acos((d * d + r2 * r2 - r1 * r1) / (2 * d * r2));
    intersection = r1 * r1 * (alpha - std::sin(2 * alpha) / 2) + r2 * r2 * (beta - std::sin(2 * beta) / 2);
  }
  return 1.0 - intersection / (a1 + a2 - intersection);
}

constexpr double kMaxOverlapError = 0.4;

bool inside(cv::Point2d p, const cv::Size& size, double margin) {
  return p.x >= margin && p.y >= margin && p.x < size.width - margin && p.y < size.height - margin;
}

// For each keypoint of A seen in B (its mapped centre inside B), the B keypoint of least overlap
// error with the mapped region, or -1 when none is within kMaxOverlapError.
std::vector<int> correspondences(const Features& a, const Features& b, const Transform& t,
                                 const cv::Size& size_a, int* common_a, int* common_b) {
  const double scale = scale_of(t.a_to_b);
  const cv::Matx23d b_to_a = inverse(t.a_to_b);
  *common_b = 0;
  for (const auto& kp : b.keypoints)
    if (inside(apply(b_to_a, kp.pt), size_a, 0.0)) ++*common_b;
  *common_a = 0;
  std::vector<int> match(a.keypoints.size(), -1);
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    const cv::Point2d mapped = apply(t.a_to_b, a.keypoints[i].pt);
    if (!inside(mapped, t.image_b.size(), 0.0)) continue;
    ++*common_a;
    double best = kMaxOverlapError;
    for (std::size_t j = 0; j < b.keypoints.size(); ++j) {
      const auto& kb = b.keypoints[j];
      const double e = overlap_error(mapped, a.keypoints[i].size * scale / 2, kb.pt, kb.size / 2);
      if (e < best) {
        best = e;
        match[i] = static_cast<int>(j);
      }
    }
  }
  return match;
}

struct Quality {
  double repeatability = 0.0;
  double precision = 0.0;
  double recall = 0.0;
  int keypoints_a = 0;
};

// Repeatability: A keypoints with a corresponding B keypoint over the smaller number of keypoints
// in the common part. Matching: nearest neighbour with Lowe's ratio 0.8; a match is correct when
// it is the ground-truth correspondence; recall is over A keypoints that have one.
Quality measure(const Features& a, const Features& b, const Transform& t, const cv::Size& size_a) {
  int common_a = 0, common_b = 0;
  const auto truth = correspondences(a, b, t, size_a, &common_a, &common_b);
  Quality q;
  q.keypoints_a = static_cast<int>(a.keypoints.size());
  int repeated = 0;
  for (int j : truth) repeated += j >= 0;
  // Distinct B keypoints claimed, so that two A keypoints on one B keypoint count once.
  std::set<int> claimed(truth.begin(), truth.end());
  claimed.erase(-1);
  q.repeatability = claimed.size() / std::max(1.0, double(std::min(common_a, common_b)));

  // Matches of A keypoints that B can see at all; those of keypoints cut off by the transformation
  // say nothing about the descriptor.
  int matches = 0, correct = 0;
  for (int i = 0; i < a.descriptors.rows; ++i) {
    if (!inside(apply(t.a_to_b, a.keypoints[i].pt), t.image_b.size(), 0.0)) continue;
    double best = 1e30, second = 1e30;
    int best_j = -1;
    for (int j = 0; j < b.descriptors.rows; ++j) {
      const double d = cv::norm(a.descriptors.row(i), b.descriptors.row(j), cv::NORM_L2SQR);
      if (d < best) {
        second = best;
        best = d;
        best_j = j;
      } else if (d < second) {
        second = d;
      }
    }
    if (best_j < 0 || best >= 0.64 * second) continue;  // ratio 0.8 on distances
    ++matches;
    if (truth[i] < 0) continue;
    // Another keypoint at (almost) the same region as the ground-truth one counts as correct too.
    const cv::Point2d mapped = apply(t.a_to_b, a.keypoints[i].pt);
    const auto& kb = b.keypoints[best_j];
    if (overlap_error(mapped, a.keypoints[i].size * scale_of(t.a_to_b) / 2, kb.pt, kb.size / 2) <
        kMaxOverlapError)
      ++correct;
  }
  q.precision = correct / std::max(1.0, double(matches));
  q.recall = correct / std::max(1.0, double(repeated));
  return q;
}

Transform rotated(const cv::Mat& image, double degrees) {
  const cv::Point2f centre((image.cols - 1) / 2.0f, (image.rows - 1) / 2.0f);
  const cv::Mat m = cv::getRotationMatrix2D(centre, degrees, 1.0);
  Transform t{"rotation " + std::to_string(int(degrees)), {}, cv::Matx23d(m)};
  cv::warpAffine(image, t.image_b, m, image.size(), cv::INTER_LINEAR);
  return t;
}

Transform scaled(const cv::Mat& image, double factor) {
  Transform t{"scale " + std::to_string(factor).substr(0, 3), {}, cv::Matx23d(factor, 0, 0, 0, factor, 0)};
  cv::resize(image, t.image_b, cv::Size(), factor, factor, factor < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  // cv::resize maps pixel centres, not corners: x_b = (x_a + 0.5) * f - 0.5.
  t.a_to_b(0, 2) = t.a_to_b(1, 2) = 0.5 * factor - 0.5;
  return t;
}

Transform photometric(const cv::Mat& image, double gain, double offset) {
  Transform t{"contrast x" + std::to_string(gain).substr(0, 3) + " +" + std::to_string(int(offset)),
              {}, cv::Matx23d(1, 0, 0, 0, 1, 0)};
  image.convertTo(t.image_b, CV_8U, gain, offset);
  return t;
}

Transform noisy(const cv::Mat& image, double sigma) {
  Transform t{"noise sigma " + std::to_string(int(sigma)), {}, cv::Matx23d(1, 0, 0, 0, 1, 0)};
  cv::Mat noise(image.size(), CV_32F);
  cv::RNG rng(12345);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat sum;
  image.convertTo(sum, CV_32F);
  sum += noise;
  sum.convertTo(t.image_b, CV_8U);
  return t;
}

Transform shifted(const cv::Mat& image, int shift) {
  Transform t{"shift " + std::to_string(shift), image.colRange(shift, image.cols).clone(),
              cv::Matx23d(1, 0, -shift, 0, 1, 0)};
  return t;
}

struct Expectation {
  double repeatability, precision, recall;
};

void check_transforms(const std::string& label, const cv::Mat& image, const nlohmann::json& params,
                      const std::vector<std::pair<Transform, Expectation>>& cases) {
  auto surf = make_surf(params);
  const Features a = extract(*surf, image);
  ASSERT_GT(a.keypoints.size(), 100u) << label;
  for (const auto& [t, expected] : cases) {
    const Features b = extract(*surf, t.image_b);
    const Quality q = measure(a, b, t, image.size());
    std::printf("[surf quality] %-10s %-18s keypoints %4d  repeatability %5.1f%%  precision %5.1f%%  recall %5.1f%%\n",
                label.c_str(), t.name.c_str(), q.keypoints_a, 100 * q.repeatability,
                100 * q.precision, 100 * q.recall);
    EXPECT_GE(q.repeatability, expected.repeatability) << label << " " << t.name;
    EXPECT_GE(q.precision, expected.precision) << label << " " << t.name;
    EXPECT_GE(q.recall, expected.recall) << label << " " << t.name;
  }
}


cv::Mat synthetic_scene() { return bearnav::procedural_texture(cv::Size(640, 480), 7); }

// Floors a little below what this SURF, which computes OpenCV's, measured on both test images
// (figures in the report); the literature's circle-overlap repeatability for SURF at such changes
// is 60-80%.
std::vector<std::pair<Transform, Expectation>> geometric_cases(const cv::Mat& image) {
  return {{rotated(image, 30), {0.55, 0.75, 0.45}},  {rotated(image, 60), {0.55, 0.75, 0.45}},
          {rotated(image, 90), {0.8, 0.9, 0.9}},    {scaled(image, 0.7), {0.65, 0.7, 0.65}},
          {scaled(image, 1.4), {0.65, 0.7, 0.65}}};
}

std::vector<std::pair<Transform, Expectation>> appearance_cases(const cv::Mat& image) {
  return {{photometric(image, 0.8, 40), {0.9, 0.8, 0.9}},
          {noisy(image, 5), {0.8, 0.9, 0.85}},
          {shifted(image, 37), {0.9, 0.9, 0.9}}};
}

TEST(SurfQuality, SyntheticSceneUnderGeometricChange) {
  const cv::Mat image = synthetic_scene();
  check_transforms("synthetic", image, nlohmann::json::object(), geometric_cases(image));
}

TEST(SurfQuality, SyntheticSceneUnderAppearanceChange) {
  const cv::Mat image = synthetic_scene();
  check_transforms("synthetic", image, nlohmann::json::object(), appearance_cases(image));
}

// A campus scene in summer; the original system's threshold of 400 leaves about 1900 keypoints.
cv::Mat outdoor_photograph() {
  return bearnav::read_gray_image(bearnav::test::shared_datasets_dir() / "michigan/images/p01/m06.png");
}
const nlohmann::json kOriginalSystemParams = {{"hessian_threshold", 400}};

TEST(SurfQuality, OutdoorPhotographUnderGeometricChange) {
  BEARNAV_REQUIRE_SHARED_DATA();
  const cv::Mat image = outdoor_photograph();
  check_transforms("outdoor", image, kOriginalSystemParams, geometric_cases(image));
}

TEST(SurfQuality, OutdoorPhotographUnderAppearanceChange) {
  BEARNAV_REQUIRE_SHARED_DATA();
  const cv::Mat image = outdoor_photograph();
  check_transforms("outdoor", image, kOriginalSystemParams, appearance_cases(image));
}

TEST(SurfQuality, UprightSurfUnderShiftAndNoise) {
  const cv::Mat image = synthetic_scene();
  check_transforms("upright", image, {{"upright", true}},
                   {{shifted(image, 37), {0.9, 0.9, 0.9}}, {noisy(image, 5), {0.8, 0.9, 0.85}}});
}

TEST(SurfQuality, ExtendedDescriptorMatchesUnderRotation) {
  const cv::Mat image = synthetic_scene();
  check_transforms("extended", image, {{"extended", true}},
                   {{rotated(image, 30), {0.55, 0.8, 0.45}}});
}

// Octave o samples every 2^o pixels, so a shift by a multiple of the coarsest step (8 pixels for
// 4 octaves) moves every sample by whole grid cells: upright SURF must then give the same
// keypoints, moved, and the same descriptors wherever the filters and descriptor windows lie
// inside both images.
TEST(SurfExactness, UprightSurfIsExactUnderHorizontalShift) {
  const int shift = 24;
  const cv::Mat wide = bearnav::procedural_texture(cv::Size(640 + shift, 480), 11);
  const cv::Mat left = wide.colRange(0, 640);
  const cv::Mat right = wide.colRange(shift, 640 + shift).clone();
  auto surf = make_surf({{"upright", true}});
  const Features a = extract(*surf, left.clone());
  const Features b = extract(*surf, right);

  // Farthest reach of a keypoint's filters and descriptor window from its centre.
  auto reach = [](const cv::KeyPoint& kp) { return 1.2 * kp.size / 9 * 11 + kp.size; };
  int compared = 0;
  for (const auto& side : {std::make_pair(&a, -shift), std::make_pair(&b, shift)}) {
    const Features& from = *side.first;
    const Features& to = side.first == &a ? b : a;
    for (int i = 0; i < static_cast<int>(from.keypoints.size()); ++i) {
      const auto& kp = from.keypoints[i];
      const double x_other = kp.pt.x + side.second;
      if (kp.pt.x - reach(kp) < 0 || x_other - reach(kp) < 0 || kp.pt.x + reach(kp) > 640 ||
          x_other + reach(kp) > 640)
        continue;
      int found = -1;
      for (int j = 0; j < static_cast<int>(to.keypoints.size()); ++j) {
        const auto& other = to.keypoints[j];
        if (std::abs(other.pt.x - x_other) < 1e-3 && other.pt.y == kp.pt.y &&
            other.size == kp.size && other.response == kp.response)
          found = j;
      }
      ASSERT_GE(found, 0) << "keypoint at (" << kp.pt.x << ", " << kp.pt.y << ") size " << kp.size
                          << " not found shifted";
      EXPECT_EQ(to.keypoints[found].class_id, kp.class_id);
      EXPECT_EQ(cv::norm(from.descriptors.row(i), to.descriptors.row(found), cv::NORM_INF), 0.0)
          << "descriptor of keypoint at (" << kp.pt.x << ", " << kp.pt.y << ") differs";
      ++compared;
    }
  }
  std::printf("[surf exactness] %d interior keypoints compared under a %d px shift\n", compared, shift);
  EXPECT_GT(compared, 200);
}

TEST(SurfFrontend, TwoThreadsGiveTheSameResultAsOne) {
  const cv::Mat image = synthetic_scene();
  for (bool upright : {false, true}) {
    const Features one = extract(*make_surf({{"upright", upright}}), image);
    const Features two = extract(*make_surf({{"upright", upright}, {"threads", 2}}), image);
    ASSERT_EQ(one.keypoints.size(), two.keypoints.size());
    for (std::size_t i = 0; i < one.keypoints.size(); ++i) {
      EXPECT_EQ(one.keypoints[i].pt, two.keypoints[i].pt);
      EXPECT_EQ(one.keypoints[i].angle, two.keypoints[i].angle);
    }
    EXPECT_EQ(cv::norm(one.descriptors, two.descriptors, cv::NORM_INF), 0.0);
  }
}

TEST(SurfFrontend, KeypointsFollowOpenCvConventions) {
  const cv::Mat image = synthetic_scene();
  auto surf = make_surf({{"extended", true}});
  const auto info = surf->descriptor_info();
  EXPECT_EQ(info.norm, cv::NORM_L2);
  EXPECT_EQ(info.type, CV_32F);
  EXPECT_EQ(info.length, 128);
  EXPECT_EQ(make_surf()->descriptor_info().length, 64);
  EXPECT_TRUE(surf->can_detect());
  EXPECT_TRUE(surf->can_describe());

  const Features f = extract(*surf, image);
  ASSERT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size()));
  ASSERT_EQ(f.descriptors.cols, 128);
  std::set<int> octaves, signs;
  for (int i = 0; i < f.descriptors.rows; ++i) {
    const auto& kp = f.keypoints[i];
    EXPECT_GE(kp.angle, 0.0f);
    EXPECT_LT(kp.angle, 360.0f);
    EXPECT_GT(kp.response, 100.0f);  // the default hessian_threshold
    EXPECT_GE(kp.size, 9.0f);
    EXPECT_NEAR(cv::norm(f.descriptors.row(i)), 1.0, 1e-4);
    octaves.insert(kp.octave);
    signs.insert(kp.class_id);
  }
  EXPECT_EQ(octaves, (std::set<int>{0, 1, 2, 3}));
  EXPECT_EQ(signs, (std::set<int>{-1, 1}));
}

// A dark disc on a bright ground must be found at its centre with a positive Laplacian (a bright
// one with a negative one), at a scale proportional to its radius.
TEST(SurfFrontend, FindsBlobsAtTheirCentreAndScale) {
  std::vector<double> sizes;
  for (int radius : {7, 14}) {
    for (int dark : {1, 0}) {
      cv::Mat image(240, 240, CV_8U, cv::Scalar(dark ? 200 : 40));
      cv::circle(image, cv::Point(121, 117), radius, cv::Scalar(dark ? 40 : 200), cv::FILLED,
                 cv::LINE_AA);
      std::vector<cv::KeyPoint> keypoints;
      make_surf()->detect(image, keypoints);
      ASSERT_FALSE(keypoints.empty());
      bearnav::keep_strongest(keypoints, 1);
      const auto& kp = keypoints[0];
      EXPECT_NEAR(kp.pt.x, 121, 0.5);
      EXPECT_NEAR(kp.pt.y, 117, 0.5);
      EXPECT_EQ(kp.class_id, dark ? 1 : -1);
      sizes.push_back(kp.size);
    }
  }
  EXPECT_NEAR(sizes[2] / sizes[0], 2.0, 0.3) << sizes[0] << " " << sizes[2];
  EXPECT_NEAR(sizes[3] / sizes[1], 2.0, 0.3) << sizes[1] << " " << sizes[3];
}

TEST(SurfFrontend, MaxFeaturesSettlesOnTheTarget) {
  const cv::Mat image = synthetic_scene();
  // Starting far too high, the threshold must come down over successive frames.
  auto surf = make_surf({{"hessian_threshold", 50000}, {"max_features", 300}});
  std::vector<std::size_t> counts;
  for (int frame = 0; frame < 10; ++frame) {
    std::vector<cv::KeyPoint> keypoints;
    surf->detect(image, keypoints);
    counts.push_back(keypoints.size());
    EXPECT_LE(keypoints.size(), 300u);
  }
  EXPECT_LT(counts.front(), 100u);
  EXPECT_GE(counts.back(), 240u);
}

// A descriptor's border passed by the pipeline is honoured before trimming to max_features, and
// reset() starts the adaptive threshold over, so that an image gives what a fresh frontend gives.
TEST(SurfFrontend, HonoursTheDetectionBorderAndResets) {
  const cv::Mat rich = synthetic_scene();
  cv::Mat dim;
  rich.convertTo(dim, CV_8U, 0.2, 90.0);
  auto surf = make_surf({{"hessian_threshold", 1}, {"max_features", 200}});
  surf->set_detection_border(60);
  std::vector<cv::KeyPoint> keypoints;
  surf->detect(rich, keypoints);
  ASSERT_EQ(keypoints.size(), 200u);
  // As BRIEF tests it: the rounded position.
  for (const auto& kp : keypoints) {
    EXPECT_GE(std::min(cvRound(kp.pt.x), cvRound(kp.pt.y)), 60);
    EXPECT_LT(cvRound(kp.pt.x), rich.cols - 60);
    EXPECT_LT(cvRound(kp.pt.y), rich.rows - 60);
  }
  std::vector<cv::KeyPoint> carried, after_reset, fresh;
  surf->detect(dim, carried);
  surf->reset();
  surf->detect(rich, keypoints);
  surf->reset();
  surf->detect(dim, after_reset);
  auto fresh_surf = make_surf({{"hessian_threshold", 1}, {"max_features", 200}});
  fresh_surf->set_detection_border(60);
  fresh_surf->detect(dim, fresh);
  EXPECT_LT(carried.size(), fresh.size());  // the rich image's threshold is too high for the dim one
  ASSERT_EQ(after_reset.size(), fresh.size());
  for (std::size_t k = 0; k < fresh.size(); ++k) EXPECT_EQ(after_reset[k].pt, fresh[k].pt);
}

TEST(SurfFrontend, DescribesKeypointsOfAnotherDetector) {
  const cv::Mat image = synthetic_scene();
  std::vector<cv::KeyPoint> keypoints = {cv::KeyPoint(100.f, 120.f, 7.f), cv::KeyPoint(300.f, 200.f, 31.f),
                                         cv::KeyPoint(2.f, 3.f, 7.f)};
  cv::Mat descriptors;
  make_surf()->compute(image, keypoints, descriptors);
  ASSERT_EQ(descriptors.rows, 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(keypoints[i].angle, 0.0f);  // orientation assigned where none was given
    EXPECT_NEAR(cv::norm(descriptors.row(i)), 1.0, 1e-4);
  }
}

TEST(SurfBadInput, DegenerateImagesGiveNoKeypoints) {
  auto surf = make_surf({{"hessian_threshold", 0}});
  for (const cv::Mat& image : {cv::Mat(), cv::Mat(34, 34, CV_8U, cv::Scalar(0)),
                               bearnav::procedural_texture(cv::Size(30, 30), 3),
                               cv::Mat(480, 640, CV_8U, cv::Scalar(128)),
                               cv::Mat(480, 640, CV_8U, cv::Scalar(255))}) {
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    surf->detect_and_compute(image, keypoints, descriptors);
    EXPECT_TRUE(keypoints.empty()) << image.cols << "x" << image.rows;
    EXPECT_EQ(descriptors.rows, 0);
  }
}

TEST(SurfBadInput, ColourImagesAreRefusedWithAClearError) {
  std::vector<cv::KeyPoint> keypoints;
  try {
    make_surf()->detect(cv::Mat(100, 100, CV_8UC3, cv::Scalar::all(0)), keypoints);
    FAIL() << "no error";
  } catch (const bearnav::Error& e) {
    EXPECT_NE(std::string(e.what()).find("8-bit greyscale"), std::string::npos) << e.what();
  }
}

TEST(SurfBadInput, OutOfRangeParametersNameTheKey) {
  const std::vector<std::pair<nlohmann::json, std::string>> bad = {
      {{{"octaves", 0}}, "/octaves"},
      {{{"octaves", 7}}, "/octaves"},
      {{{"layers", 2}}, "/layers"},
      {{{"hessian_threshold", -1}}, "/hessian_threshold"},
      {{{"threads", 0}}, "/threads"},
      {{{"max_features", -5}}, "/max_features"},
      {{{"upright", "yes"}}, "/upright"}};
  for (const auto& [params, pointer] : bad) {
    try {
      make_surf(params);
      ADD_FAILURE() << params.dump() << " accepted";
    } catch (const bearnav::ParamError& e) {
      EXPECT_EQ(e.pointer(), pointer) << params.dump();
    }
  }
}

}  // namespace
