#include "renderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace bearnav::sim {
namespace {

constexpr double kNearestSurface = 0.05;  // m; closer surfaces are behind the lens
constexpr float kSkyTop = 235.f;
constexpr float kSkyHorizon = 205.f;
constexpr float kNightAmbient = 0.03f;
constexpr double kHeadlightHalfRange = 5.0;  // m at which the headlight has half its intensity
constexpr double kHeadlightGain = 1.6;

// The mip level whose texels are about one pixel wide.
int mip_level(double texels_per_pixel, std::size_t levels) {
  if (texels_per_pixel <= 1.0) return 0;
  return std::min(static_cast<int>(levels) - 1, static_cast<int>(std::log2(texels_per_pixel)));
}

int wrap(int value, int size) {
  const int r = value % size;
  return r < 0 ? r + size : r;
}

double smoothstep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace

double Camera::focal_px() const { return 0.5 * width / std::tan(0.5 * horizontal_fov); }

Renderer::Renderer(const World& world, const Camera& camera, const Appearance& appearance,
                   std::uint64_t noise_seed)
    : world_(world),
      camera_(camera),
      appearance_(appearance),
      rng_(noise_seed),
      focal_(camera.focal_px()),
      radiance_(camera.height, camera.width, CV_32F),
      distance_(camera.height, camera.width, CV_32F),
      headlight_cone_(camera.height, camera.width, CV_32F) {
  const double cx = 0.5 * camera_.width;
  const double cy = 0.5 * camera_.height;
  for (int r = 0; r < camera_.height; ++r)
    for (int c = 0; c < camera_.width; ++c) {
      const double x = (c + 0.5 - cx) / focal_;
      const double y = (r + 0.5 - cy) / focal_;
      const double cos_off_axis = 1.0 / std::sqrt(1 + x * x + y * y);
      // A torch's beam: full within 15 degrees of its axis, dark beyond 35.
      headlight_cone_.at<float>(r, c) = static_cast<float>(
          smoothstep(std::cos(35 * CV_PI / 180), std::cos(15 * CV_PI / 180), cos_off_axis));
    }
}

void Renderer::paint_sky_and_ground(const Pose2D& pose) {
  const double cx = 0.5 * camera_.width;
  const double cy = 0.5 * camera_.height;
  const double forward_x = std::cos(pose.theta), forward_y = std::sin(pose.theta);
  const double right_x = std::sin(pose.theta), right_y = -std::cos(pose.theta);
  const auto& levels = world_.ground.levels;
  for (int r = 0; r < camera_.height; ++r) {
    float* radiance = radiance_.ptr<float>(r);
    float* distance = distance_.ptr<float>(r);
    const double below_horizon = r + 0.5 - cy;
    if (below_horizon <= 0) {
      const float sky = kSkyHorizon + (kSkyTop - kSkyHorizon) * float((cy - r) / cy);
      std::fill(radiance, radiance + camera_.width, sky);
      std::fill(distance, distance + camera_.width, std::numeric_limits<float>::infinity());
      continue;
    }
    const double depth = focal_ * camera_.mount_height / below_horizon;
    // Ground seen at a grazing angle is foreshortened: a pixel covers more along the view.
    const double metres_per_pixel = std::max(depth / focal_, depth * depth / (focal_ * camera_.mount_height));
    const int level = mip_level(metres_per_pixel * kGroundTexelsPerMetre, levels.size());
    const cv::Mat& texture = levels[level];
    const double texels_per_metre = kGroundTexelsPerMetre / (1 << level);
    const double y_over_f = below_horizon / focal_;
    for (int c = 0; c < camera_.width; ++c) {
      const double x_over_f = (c + 0.5 - cx) / focal_;
      const double ground_x = pose.x + depth * (forward_x + right_x * x_over_f);
      const double ground_y = pose.y + depth * (forward_y + right_y * x_over_f);
      const int tu = wrap(static_cast<int>(std::floor(ground_x * texels_per_metre)), texture.cols);
      const int tv = wrap(static_cast<int>(std::floor(ground_y * texels_per_metre)), texture.rows);
      radiance[c] = texture.at<std::uint8_t>(tv, tu);
      distance[c] = static_cast<float>(depth * std::sqrt(1 + x_over_f * x_over_f + y_over_f * y_over_f));
    }
  }
}

void Renderer::paint_span(int column, const Hit& hit, double z_low, double z_high) {
  const double cy = 0.5 * camera_.height;
  const double top = cy - focal_ * (z_high - camera_.mount_height) / hit.depth;
  const double bottom = cy - focal_ * (z_low - camera_.mount_height) / hit.depth;
  const int first_row = std::max(0, static_cast<int>(std::ceil(top - 0.5)));
  const int last_row = std::min(camera_.height - 1, static_cast<int>(std::floor(bottom - 0.5)));
  if (first_row > last_row) return;

  const auto& levels = world_.textures[hit.object->texture].levels;
  const int level = mip_level(hit.depth / focal_ * kObjectTexelsPerMetre, levels.size());
  const cv::Mat& texture = levels[level];
  const double texels_per_metre = kObjectTexelsPerMetre / (1 << level);
  const int tu = wrap(static_cast<int>(std::floor((hit.object->texture_offset + hit.along) *
                                                  texels_per_metre)),
                      texture.cols);
  // Texture rows run down from the texture's top edge at kTextureHeightMetres, linear in the row.
  const double metres_per_row = hit.depth / focal_;
  const double x_over_f = (column + 0.5 - 0.5 * camera_.width) / focal_;
  for (int r = first_row; r <= last_row; ++r) {
    const double z = camera_.mount_height + (cy - r - 0.5) * metres_per_row;
    const int tv = std::clamp(static_cast<int>((kTextureHeightMetres - z) * texels_per_metre), 0,
                              texture.rows - 1);
    radiance_.at<float>(r, column) = hit.object->shade * texture.at<std::uint8_t>(tv, tu);
    const double y_over_f = (r + 0.5 - cy) / focal_;
    distance_.at<float>(r, column) = static_cast<float>(
        hit.depth * std::sqrt(1 + x_over_f * x_over_f + y_over_f * y_over_f));
  }
}

void Renderer::paint_objects(const Pose2D& pose) {
  const double cx = 0.5 * camera_.width;
  const cv::Point2d origin(pose.x, pose.y);
  const cv::Point2d forward(std::cos(pose.theta), std::sin(pose.theta));
  const cv::Point2d right(std::sin(pose.theta), -std::cos(pose.theta));
  const auto cross = [](const cv::Point2d& p, const cv::Point2d& q) { return p.x * q.y - p.y * q.x; };
  for (int c = 0; c < camera_.width; ++c) {
    // Scaled so that the ray parameter is the depth along the optical axis.
    const cv::Point2d ray = forward + right * ((c + 0.5 - cx) / focal_);
    hits_.clear();
    for (const auto& object : world_.objects) {
      const cv::Point2d span = object.b - object.a;
      const double denominator = cross(ray, span);
      if (std::abs(denominator) < 1e-12) continue;
      const cv::Point2d to_a = object.a - origin;
      const double depth = cross(to_a, span) / denominator;
      const double fraction = cross(to_a, ray) / denominator;
      if (depth < kNearestSurface || fraction < 0 || fraction > 1) continue;
      hits_.push_back({depth, fraction * cv::norm(span), &object});
    }
    std::sort(hits_.begin(), hits_.end(), [](const Hit& p, const Hit& q) { return p.depth > q.depth; });
    for (const auto& hit : hits_) {
      const WorldObject& object = *hit.object;
      if (!object.tree) {
        paint_span(c, hit, 0.0, object.height);
        continue;
      }
      const double half_width = 0.5 * cv::norm(object.b - object.a);
      const double offset = (hit.along - half_width) / half_width;  // -1..1 across the crown
      const double crown_centre = 0.675 * object.height;
      const double crown_radius = 0.325 * object.height;
      if (std::abs(hit.along - half_width) < std::max(0.06, 0.05 * half_width))
        paint_span(c, hit, 0.0, crown_centre);
      if (std::abs(offset) < 1.0) {
        const double ragged = 1.0 + 0.12 * std::sin(7 * offset + object.crown_phase) +
                              0.08 * std::sin(17 * offset + 2 * object.crown_phase);
        const double reach = crown_radius * std::sqrt(1 - offset * offset) * ragged;
        paint_span(c, hit, crown_centre - reach, std::min(object.height, crown_centre + reach));
      }
    }
  }
}

cv::Mat Renderer::finish() {
  cv::Mat lit = radiance_;
  if (appearance_.night) {
    cv::Mat falloff = distance_ * (1.0 / kHeadlightHalfRange);
    cv::multiply(falloff, falloff, falloff);
    falloff = 1.0 + falloff;
    cv::Mat beam;
    cv::divide(headlight_cone_ * kHeadlightGain, falloff, beam);
    lit = radiance_.mul(beam + kNightAmbient);
  }
  cv::Mat image;
  lit.convertTo(image, CV_8U, appearance_.contrast,
                128.0 * (1.0 - appearance_.contrast) + appearance_.brightness);
  if (appearance_.blur > 0) cv::GaussianBlur(image, image, cv::Size(), appearance_.blur);
  if (appearance_.noise > 0) {
    cv::Mat noise(image.size(), CV_16S);
    rng_.fill(noise, cv::RNG::NORMAL, 0, appearance_.noise);
    cv::Mat noisy;
    image.convertTo(noisy, CV_16S);
    noisy += noise;
    noisy.convertTo(image, CV_8U);
  }
  return image;
}

cv::Mat Renderer::render(const Pose2D& pose) {
  paint_sky_and_ground(pose);
  paint_objects(pose);
  return finish();
}

}  // namespace bearnav::sim
