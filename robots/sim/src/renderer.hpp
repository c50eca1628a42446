#pragma once
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "bearnav/robot.hpp"
#include "world.hpp"

namespace bearnav::sim {

// A pinhole camera at the robot's centre, looking along its heading, optical axis level.
struct Camera {
  int width = 320;
  int height = 240;
  double horizontal_fov = 0.785398;  // rad
  double mount_height = 0.3;         // m above the ground
  double focal_px() const;
};

struct Appearance {
  double brightness = 0.0;  // added grey levels
  double contrast = 1.0;    // gain about mid-grey
  double noise = 0.0;       // sensor noise, standard deviation in grey levels
  double blur = 0.0;        // Gaussian blur sigma in pixels (defocus, motion)
  bool night = false;       // dark, lit only by a headlight cone along the optical axis
};

// Renders the world column by column: each column is a ray in the ground plane, the surfaces it
// crosses are painted far to near, and rows below the horizon show the textured ground.
class Renderer {
 public:
  Renderer(const World& world, const Camera& camera, const Appearance& appearance,
           std::uint64_t noise_seed);

  // 8-bit greyscale image seen from `pose`; each call draws fresh sensor noise.
  cv::Mat render(const Pose2D& pose);

 private:
  struct Hit {
    double depth;     // along the optical axis, m
    double along;     // position along the object from its end `a`, m
    const WorldObject* object;
  };
  void paint_sky_and_ground(const Pose2D& pose);
  void paint_objects(const Pose2D& pose);
  void paint_span(int column, const Hit& hit, double z_low, double z_high);
  cv::Mat finish();

  const World& world_;
  Camera camera_;
  Appearance appearance_;
  cv::RNG rng_;
  double focal_;
  cv::Mat radiance_;       // CV_32F, grey levels before lighting and exposure
  cv::Mat distance_;       // CV_32F, metres from the camera, for the headlight's fall-off
  cv::Mat headlight_cone_;  // CV_32F, the headlight's intensity per pixel direction
  std::vector<Hit> hits_;
};

}  // namespace bearnav::sim
