#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "bearnav/error.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/synthetic.hpp"

namespace bearnav::sim {
namespace {

constexpr int kProceduralTextures = 8;
constexpr int kPlacementAttempts = 8;
const cv::Size kObjectTextureSize(1024, 512);  // 8 m x 4 m at kObjectTexelsPerMetre
const cv::Size kGroundTextureSize(512, 512);  // 16 m x 16 m, then repeats

double distance_to_segment(const cv::Point2d& p, const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Point2d e = b - a;
  const double along = std::clamp((p - a).dot(e) / e.dot(e), 0.0, 1.0);
  return cv::norm(p - (a + along * e));
}

bool keeps_clear(const WorldObject& object, const std::vector<Pose2D>& path, double clearance) {
  return std::all_of(path.begin(), path.end(), [&](const Pose2D& pose) {
    return distance_to_segment({pose.x, pose.y}, object.a, object.b) >= clearance;
  });
}

std::vector<cv::Mat> load_texture_folder(const std::filesystem::path& folder) {
  const std::string pointer = "/world/texture_folder";
  if (!std::filesystem::is_directory(folder))
    throw ParamError(pointer, "\"" + folder.string() + "\" is not a folder of images");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    std::string extension = entry.path().extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(), ::tolower);
    if (extension == ".png" || extension == ".jpg" || extension == ".jpeg" ||
        extension == ".bmp" || extension == ".pgm")
      files.push_back(entry.path());
  }
  if (files.empty())
    throw ParamError(pointer, "\"" + folder.string() + "\" holds no .png, .jpg, .bmp or .pgm image");
  std::sort(files.begin(), files.end());
  std::vector<cv::Mat> images;
  for (const auto& file : files) {
    const cv::Mat image = read_gray_image(file);
    // An image spans the texture height; its width keeps the aspect ratio.
    const int rows = kObjectTextureSize.height;
    const int cols = std::max(64, static_cast<int>(std::lround(rows * image.cols / double(image.rows))));
    cv::Mat resized;
    cv::resize(image, resized, cv::Size(cols, rows), 0, 0, cv::INTER_AREA);
    images.push_back(resized);
  }
  return images;
}

cv::Mat ground_image(std::uint32_t seed) {
  // A floor is darker and flatter than the scenery, so most features come from the surfaces that
  // carry bearing information, as on a real floor or road.
  cv::Mat ground;
  procedural_texture(kGroundTextureSize, seed ^ 0x6a09e667u).convertTo(ground, CV_8U, 0.3, 60);
  // Softened, as the nearest ground is magnified several times and would otherwise show texel
  // blocks whose corners no real floor has.
  cv::GaussianBlur(ground, ground, cv::Size(), 1.0);
  return ground;
}

struct TextureSet {
  std::vector<MipTexture> objects;
  MipTexture ground;
};

// The procedural textures depend on the seed alone and take most of a backend's start-up, so
// backends created one after another with the same seed (a teach and its repeats, a test suite)
// share them. cv::Mat copies share pixels, and nobody writes to a texture.
TextureSet procedural_textures(std::uint32_t seed) {
  static std::mutex mutex;
  static std::uint32_t cached_seed = 0;
  static TextureSet cached;
  const std::lock_guard<std::mutex> lock(mutex);
  if (cached.objects.empty() || cached_seed != seed) {
    cached = TextureSet{};
    for (int i = 0; i < kProceduralTextures; ++i)
      cached.objects.push_back(
          make_mip_texture(procedural_texture(kObjectTextureSize, seed * 7919u + i), 16));
    cached.ground = make_mip_texture(ground_image(seed), 16);
    cached_seed = seed;
  }
  return cached;
}

WorldObject random_object(cv::RNG& rng, const Pose2D& beside, const WorldLayout& layout,
                          double sun_azimuth, int texture_count) {
  WorldObject object;
  object.tree = rng.uniform(0.0, 1.0) < 0.35;
  const double width = object.tree ? rng.uniform(1.0, 2.2) : rng.uniform(1.2, 4.0);
  object.height = object.tree ? rng.uniform(2.5, kTextureHeightMetres)
                              : rng.uniform(1.2, kTextureHeightMetres);
  const double side = rng.uniform(0.0, 1.0) < 0.5 ? 1.0 : -1.0;
  const double distance = rng.uniform(layout.min_distance, layout.max_distance);
  const double along = rng.uniform(-0.5, 0.5);
  const cv::Point2d heading(std::cos(beside.theta), std::sin(beside.theta));
  const cv::Point2d left(-heading.y, heading.x);
  const cv::Point2d centre = cv::Point2d(beside.x, beside.y) + side * distance * left + along * heading;
  // Mostly facing the path, as buildings and hedges along a road do.
  const cv::Point2d to_path = cv::Point2d(beside.x, beside.y) - centre;
  const double facing = std::atan2(to_path.y, to_path.x) + rng.uniform(-0.5, 0.5);
  const cv::Point2d direction(-std::sin(facing), std::cos(facing));
  object.a = centre - 0.5 * width * direction;
  object.b = centre + 0.5 * width * direction;
  object.texture = rng.uniform(0, texture_count);
  object.texture_offset = rng.uniform(0.0, 8.0);
  object.shade = static_cast<float>(0.55 + 0.45 * std::abs(std::cos(facing - sun_azimuth)));
  object.crown_phase = rng.uniform(0.0, 2 * CV_PI);
  return object;
}

}  // namespace

MipTexture make_mip_texture(const cv::Mat& image, int min_side) {
  MipTexture texture;
  texture.levels.push_back(image);
  while (std::min(texture.levels.back().cols, texture.levels.back().rows) / 2 >= min_side) {
    const cv::Mat& last = texture.levels.back();
    cv::Mat half;
    cv::resize(last, half, cv::Size(last.cols / 2, last.rows / 2), 0, 0, cv::INTER_AREA);
    texture.levels.push_back(half);
  }
  return texture;
}

World build_world(const std::vector<Pose2D>& path, const WorldLayout& layout) {
  World world;
  const TextureSet textures = procedural_textures(layout.seed);
  world.ground = textures.ground;
  if (layout.texture_folder.empty()) {
    world.textures = textures.objects;
  } else {
    for (const auto& image : load_texture_folder(layout.texture_folder))
      world.textures.push_back(make_mip_texture(image, 16));
  }

  cv::RNG rng(layout.seed);
  const double sun_azimuth = rng.uniform(0.0, 2 * CV_PI);
  // `path` is sampled evenly, so an index is a distance along it.
  const int count = std::max(1, static_cast<int>(std::lround(
                                    layout.objects_per_metre * path_length(path))));
  for (int k = 0; k < count; ++k) {
    const std::size_t index = std::min(
        path.size() - 1, static_cast<std::size_t>((k + rng.uniform(0.0, 1.0)) / count * path.size()));
    for (int attempt = 0; attempt < kPlacementAttempts; ++attempt) {
      const WorldObject object = random_object(rng, path[index], layout, sun_azimuth,
                                               static_cast<int>(world.textures.size()));
      if (keeps_clear(object, path, layout.clearance)) {
        world.objects.push_back(object);
        break;
      }
    }
  }
  return world;
}

double path_length(const std::vector<Pose2D>& path) {
  double length = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i)
    length += std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
  return length;
}

void change_world(World& world, const std::vector<Pose2D>& path, const WorldLayout& layout,
                  double moved_fraction, double removed_fraction) {
  cv::RNG rng(layout.seed ^ 0xbb67ae85u);
  std::vector<WorldObject> kept;
  for (const auto& object : world.objects) {
    // Every object draws the same numbers whatever the fractions, so the picks are nested.
    const double pick = rng.uniform(0.0, 1.0);
    const double shift = rng.uniform(0.5, 1.5);
    const double shift_direction = rng.uniform(0.0, 2 * CV_PI);
    const double turn = rng.uniform(-0.6, 0.6);
    if (pick < removed_fraction) continue;
    if (pick >= removed_fraction + moved_fraction) {
      kept.push_back(object);
      continue;
    }
    const cv::Point2d centre = 0.5 * (object.a + object.b) +
                               shift * cv::Point2d(std::cos(shift_direction), std::sin(shift_direction));
    const cv::Point2d half = 0.5 * (object.b - object.a);
    const cv::Point2d turned(half.x * std::cos(turn) - half.y * std::sin(turn),
                             half.x * std::sin(turn) + half.y * std::cos(turn));
    WorldObject moved = object;
    moved.a = centre - turned;
    moved.b = centre + turned;
    // An object that would end up across the path stays where it was.
    kept.push_back(keeps_clear(moved, path, layout.clearance) ? moved : object);
  }
  world.objects = std::move(kept);
}

}  // namespace bearnav::sim
