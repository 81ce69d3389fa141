#include "depth_noise.hpp"

#include <algorithm>
#include <cmath>

namespace mspipe::synthetic {

double depth_noise_std(const DepthNoiseModel& model, double z) {
  return model.std_at_reference_m * std::pow(std::max(z, 0.0) / model.reference_depth_m, model.exponent);
}

void apply_depth_noise(cv::Mat& depth, const cv::Mat& specular, const DepthNoiseModel& model, std::mt19937_64& rng) {
  CV_Assert(depth.type() == CV_32FC1);
  CV_Assert(specular.empty() || (specular.type() == CV_32FC1 && specular.size() == depth.size()));
  const cv::Mat truth = depth.clone();  // edges are found on the noise-free depth
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const float jump = static_cast<float>(model.edge_jump_m);
  for (int y = 0; y < depth.rows; ++y) {
    const float* t = truth.ptr<float>(y);
    const float* up = truth.ptr<float>(std::max(0, y - 1));
    const float* down = truth.ptr<float>(std::min(depth.rows - 1, y + 1));
    const float* s = specular.empty() ? nullptr : specular.ptr<float>(y);
    float* d = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      // Draw every random number for every pixel: the pattern does not shift with the scene.
      const float g = n(rng), e = u(rng), h = u(rng);
      if (t[x] <= 0) continue;
      const float l = t[std::max(0, x - 1)], r = t[std::min(depth.cols - 1, x + 1)];
      bool edge = false;
      for (float v : {l, r, up[x], down[x]}) edge = edge || v <= 0 || std::abs(v - t[x]) > jump;
      if ((edge && e < model.edge_dropout) || (s && s[x] > model.specular_threshold) || h < model.hole_fraction) {
        d[x] = 0.0f;
        continue;
      }
      d[x] = std::max(0.0f, t[x] + static_cast<float>(depth_noise_std(model, t[x])) * g);
    }
  }
}

}  // namespace mspipe::synthetic
