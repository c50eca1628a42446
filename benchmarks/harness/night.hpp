#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

namespace bearnav::bench {

// Photometric stand-ins for night: the shared sets change with season and daylight but hold no
// night images, so a pipeline's robustness to the dark is tested on views darkened synthetically.
// `transforms` is a list of steps, each {"type": ..., params}; see default_transform_params().
// Throws ParamError (pointer relative to the list) on an unknown type or a bad parameter.
void check_transforms(const nlohmann::json& transforms);

// Applies the steps in order. The same image, steps and seed give the same result everywhere.
cv::Mat apply_transforms(const cv::Mat& gray, const nlohmann::json& transforms, std::uint64_t seed);

}  // namespace bearnav::bench
