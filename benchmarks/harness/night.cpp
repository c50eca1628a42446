#include "night.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "bearnav/config.hpp"
#include "bearnav/error.hpp"
#include "bearnav/params.hpp"

namespace bearnav::bench {
namespace {

// Defaults chosen to look like a dim street at night from a robot's camera.
const nlohmann::json& transform_defaults() {
  static const nlohmann::json defaults = nlohmann::json::parse(R"({
    "darken": {"gain": 0.15, "gamma": 1.0, "read_noise": 3.0, "shot_noise": 0.6},
    "headlight": {"center_x": 0.5, "center_y": 0.75, "radius": 0.35, "ambient": 0.08,
                  "read_noise": 3.0, "shot_noise": 0.6},
    "motion_blur": {"length_px": 9, "angle_deg": 0.0},
    "exposure": {"factor": 2.5}
  })");
  return defaults;
}

std::vector<std::string> transform_types() {
  std::vector<std::string> types;
  for (const auto& item : transform_defaults().items()) types.push_back(item.key());
  return types;
}

Params step_params(const nlohmann::json& step, const std::string& pointer, std::string* type) {
  if (!step.is_object() || !step.contains("type") || !step["type"].is_string())
    throw ParamError(pointer + "/type", "missing; expected one of darken, headlight, motion_blur, "
                                        "exposure");
  *type = step["type"].get<std::string>();
  if (!transform_defaults().contains(*type)) {
    std::string hint = nearest(*type, transform_types());
    throw ParamError(pointer + "/type", "unknown transform \"" + *type + "\"" +
                                            (hint.empty() ? "" : " (did you mean \"" + hint + "\"?)") +
                                            "; expected darken, headlight, motion_blur or exposure");
  }
  nlohmann::json values = step;
  values.erase("type");
  return Params(merge_checked(transform_defaults()[*type], values, pointer), pointer);
}

// Photon shot noise grows with the square root of the signal, read noise is constant; together
// they make dark images grainy the way a real sensor at high gain does.
void add_sensor_noise(cv::Mat& image, const Params& p, cv::RNG& rng) {
  cv::Mat gaussian(image.size(), CV_32F);
  rng.fill(gaussian, cv::RNG::NORMAL, 0.0, 1.0);
  cv::Mat sigma;
  cv::sqrt(cv::max(image, 0.0), sigma);
  sigma = sigma * p.non_negative_number("shot_noise") + p.non_negative_number("read_noise");
  image += gaussian.mul(sigma);
}

void apply_step(cv::Mat& image, const std::string& type, const Params& p, cv::RNG& rng) {
  if (type == "darken") {
    cv::Mat normalised = image / 255.0;
    cv::pow(normalised, p.positive_number("gamma"), normalised);
    image = normalised * (255.0 * p.number_in("gain", 0.0, 1.0));
    add_sensor_noise(image, p, rng);
  } else if (type == "headlight") {
    // A cone of light falling off as a Gaussian from the beam centre; the rest is ambient.
    const double cx = p.number_in("center_x", 0, 1) * image.cols;
    const double cy = p.number_in("center_y", 0, 1) * image.rows;
    const double radius = p.positive_number("radius") * image.cols;
    const double ambient = p.number_in("ambient", 0, 1);
    cv::Mat light(image.size(), CV_32F);
    for (int y = 0; y < image.rows; ++y) {
      float* row = light.ptr<float>(y);
      for (int x = 0; x < image.cols; ++x) {
        const double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (radius * radius);
        row[x] = static_cast<float>(ambient + (1.0 - ambient) * std::exp(-0.5 * r2));
      }
    }
    image = image.mul(light);
    add_sensor_noise(image, p, rng);
  } else if (type == "motion_blur") {
    const int length = p.integer_in("length_px", 1, 101);
    const double angle = p.number("angle_deg") * CV_PI / 180.0;
    cv::Mat kernel = cv::Mat::zeros(length, length, CV_32F);
    const double c = (length - 1) / 2.0;
    cv::line(kernel, cv::Point2d(c - c * std::cos(angle), c - c * std::sin(angle)),
             cv::Point2d(c + c * std::cos(angle), c + c * std::sin(angle)), cv::Scalar(1.0));
    kernel /= cv::sum(kernel)[0];
    cv::filter2D(image, image, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  } else if (type == "exposure") {
    image *= p.positive_number("factor");  // saturation comes from the final clip to 8 bits
  }
}

}  // namespace

void check_transforms(const nlohmann::json& transforms) {
  if (!transforms.is_array()) throw ParamError("", "expected a list of transform steps");
  for (size_t i = 0; i < transforms.size(); ++i) {
    std::string type;
    const std::string pointer = "/" + std::to_string(i);
    Params p = step_params(transforms[i], pointer, &type);
    // Reading every value once checks its type and range before any image is touched.
    cv::Mat probe(128, 128, CV_32F, cv::Scalar(100));
    cv::RNG rng(0);
    apply_step(probe, type, p, rng);
  }
}

cv::Mat apply_transforms(const cv::Mat& gray, const nlohmann::json& transforms,
                         std::uint64_t seed) {
  cv::Mat image;
  gray.convertTo(image, CV_32F);
  cv::RNG rng(seed);
  for (size_t i = 0; i < transforms.size(); ++i) {
    std::string type;
    Params p = step_params(transforms[i], "/" + std::to_string(i), &type);
    apply_step(image, type, p, rng);
  }
  cv::Mat result;
  image.convertTo(result, CV_8U);  // saturates: over-exposure clips, noise cannot wrap around
  return result;
}

}  // namespace bearnav::bench
