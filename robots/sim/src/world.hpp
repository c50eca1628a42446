#pragma once
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

#include "bearnav/robot.hpp"

namespace bearnav::sim {

// A greyscale texture with its mip levels (each half the size of the one before), so that distant
// surfaces are sampled from a level whose texels match the pixels and do not alias into noise.
struct MipTexture {
  std::vector<cv::Mat> levels;  // CV_8U
};
MipTexture make_mip_texture(const cv::Mat& image, int min_side);

// A vertical surface standing on the ground between two points. Walls are opaque up to `height`;
// trees are a trunk under a crown whose outline is irregular.
struct WorldObject {
  cv::Point2d a;
  cv::Point2d b;
  double height = 0.0;
  bool tree = false;
  int texture = 0;
  double texture_offset = 0.0;  // metres into the texture where `a` lies
  float shade = 1.0f;           // daylight brightness of its face, from its orientation to the sun
  double crown_phase = 0.0;     // irregularity of a tree's crown outline
};

struct WorldLayout {
  std::uint32_t seed = 1;
  double objects_per_metre = 1.5;  // along the path, both sides together
  double min_distance = 2.0;       // from the path point they are placed beside
  double max_distance = 8.0;
  double clearance = 1.5;          // no object closer than this to any point of the path
  std::filesystem::path texture_folder;  // empty: procedural textures
};

struct World {
  std::vector<WorldObject> objects;
  std::vector<MipTexture> textures;
  MipTexture ground;
};

// Texels per metre of the finest level of the object textures and of the ground texture.
inline constexpr double kObjectTexelsPerMetre = 128.0;
inline constexpr double kGroundTexelsPerMetre = 32.0;
// Object textures span this height; no object is taller.
inline constexpr double kTextureHeightMetres = 4.0;

double path_length(const std::vector<Pose2D>& path);

// Scatters objects beside the path (deterministic from the seed), so that any path has scenery.
World build_world(const std::vector<Pose2D>& path, const WorldLayout& layout);

// The appearance change between teach and repeat: removes a fraction of the objects and moves
// another. Which objects are picked depends on the seed only, so fractions of 0.1 and 0.2 pick
// nested sets.
void change_world(World& world, const std::vector<Pose2D>& path, const WorldLayout& layout,
                  double moved_fraction, double removed_fraction);

}  // namespace bearnav::sim
