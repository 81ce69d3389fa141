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
  // Every random number for every pixel, drawn in bulk (cv::RNG: fast, seeded from rng): the
  // pattern does not shift with the scene.
  cv::RNG draw(rng());
  cv::Mat gauss(depth.size(), CV_32FC1), edge_u(depth.size(), CV_32FC1), hole_u(depth.size(), CV_32FC1);
  draw.fill(gauss, cv::RNG::NORMAL, 0.0, 1.0);
  draw.fill(edge_u, cv::RNG::UNIFORM, 0.0, 1.0);
  draw.fill(hole_u, cv::RNG::UNIFORM, 0.0, 1.0);
  const float jump = static_cast<float>(model.edge_jump_m);
  for (int y = 0; y < depth.rows; ++y) {
    const float* t = truth.ptr<float>(y);
    const float* up = truth.ptr<float>(std::max(0, y - 1));
    const float* down = truth.ptr<float>(std::min(depth.rows - 1, y + 1));
    const float* s = specular.empty() ? nullptr : specular.ptr<float>(y);
    float* d = depth.ptr<float>(y);
    const float* gs = gauss.ptr<float>(y);
    const float* es = edge_u.ptr<float>(y);
    const float* hs = hole_u.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      const float g = gs[x], e = es[x], h = hs[x];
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
