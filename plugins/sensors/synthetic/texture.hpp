// Procedural tissue texture: one BGR image over the scene's (x, y) extent,
// precomputed once and sampled by UV when rendering. Organ base colours,
// multi-scale mottling, branching vessels and small high-contrast spots give
// ORB-style detectors corners to find.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>

#include "scene.hpp"

namespace mspipe::synthetic {

struct TextureOptions {
  double texel_m = 0.000125;  ///< size of one texel on the tissue
  bool detailed = true;       ///< false: flat organ colours only
  std::uint64_t seed = 1;
};

/// The tissue texture over [x_min, x_max] x [y_min, y_max] of the scene:
/// texel (u, v) lies at x = x_min + u * texel, y = y_min + v * texel.
class TissueTexture {
 public:
  TissueTexture(const Scene& scene, const TextureOptions& options);
  const cv::Mat& image() const { return image_; }  ///< CV_8UC3 BGR
  /// Texel coordinates of a world point (x, y).
  Eigen::Vector2f uv(float x, float y) const { return {(x - x0_) * inv_texel_, (y - y0_) * inv_texel_}; }
  /// Bilinear sample at texel coordinates (clamped to the image), BGR in [0, 255].
  Eigen::Vector3f sample(float u, float v) const;

 private:
  cv::Mat image_;
  float x0_ = 0, y0_ = 0, inv_texel_ = 1;
};

}  // namespace mspipe::synthetic
