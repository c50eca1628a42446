#pragma once
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "bearnav/features.hpp"
#include "bearnav/voting.hpp"

namespace bearnav::test {

// A feature plugin of this build tree, created by name with `params` over its defaults.
std::shared_ptr<FeatureFrontend> make_frontend(const std::string& name,
                                               const nlohmann::json& params = nlohmann::json::object());

// Hamming distance between row `row_a` of `a` and row `row_b` of `b` (8-bit descriptors).
int hamming(const cv::Mat& a, int row_a, const cv::Mat& b, int row_b);

// Mean Hamming distance between corresponding rows of two descriptor matrices of equal size.
double mean_row_hamming(const cv::Mat& a, const cv::Mat& b);

struct DisplacementMode {
  int shift_px = 0;  // most frequent rounded horizontal displacement
  int count = 0;     // matches at exactly that displacement
};
DisplacementMode horizontal_displacement_mode(const std::vector<Match>& matches);

// A copy of `image` with zero-mean Gaussian noise of `sigma` grey levels, saturated to 0..255.
cv::Mat with_gaussian_noise(const cv::Mat& image, double sigma, std::uint64_t seed);

}  // namespace bearnav::test
