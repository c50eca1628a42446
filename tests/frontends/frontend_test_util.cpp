#include "frontend_test_util.hpp"

#include <cmath>
#include <map>

#include "test_support.hpp"

namespace bearnav::test {

std::shared_ptr<FeatureFrontend> make_frontend(const std::string& name,
                                               const nlohmann::json& params) {
  return build_registry().create_as<FeatureFrontend>(name, PluginKind::Feature, params);
}

int hamming(const cv::Mat& a, int row_a, const cv::Mat& b, int row_b) {
  return static_cast<int>(cv::norm(a.row(row_a), b.row(row_b), cv::NORM_HAMMING));
}

double mean_row_hamming(const cv::Mat& a, const cv::Mat& b) {
  double total = 0.0;
  for (int r = 0; r < a.rows; ++r) total += hamming(a, r, b, r);
  return a.rows > 0 ? total / a.rows : 0.0;
}

DisplacementMode horizontal_displacement_mode(const std::vector<Match>& matches) {
  std::map<int, int> votes;
  for (const Match& m : matches)
    ++votes[static_cast<int>(std::lround(m.view_point.x - m.map_point.x))];
  DisplacementMode mode;
  for (const auto& [shift, count] : votes) {
    if (count > mode.count) mode = {shift, count};
  }
  return mode;
}

cv::Mat with_gaussian_noise(const cv::Mat& image, double sigma, std::uint64_t seed) {
  cv::Mat noise(image.size(), CV_32F);
  cv::RNG random(seed);
  random.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat noisy;
  image.convertTo(noisy, CV_32F);
  noisy += noise;
  noisy.convertTo(noisy, CV_8U);
  return noisy;
}

}  // namespace bearnav::test
