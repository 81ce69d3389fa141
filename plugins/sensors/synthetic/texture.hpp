// Procedural tissue texture: one BGR image over the scene's (x, y) extent,
// precomputed once and sampled by UV when rendering. Organ base colours,
// multi-scale mottling, branching vessels and small high-contrast spots give
// ORB-style detectors corners to find.
#pragma once

#include <Eigen/Core>
#include <algorithm>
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
  /// The organs' base colours carrying the detail of a real-tissue atlas
  /// (real_texture.hpp, of this texture's size): `organ_tint` 0 keeps the real
  /// colours, 1 gives each organ its base colour.
  TissueTexture(const Scene& scene, const TextureOptions& options, const cv::Mat& real_atlas, double organ_tint);
  const cv::Mat& image() const { return image_; }  ///< CV_8UC3 BGR
  /// Texel coordinates of a world point (x, y).
  Eigen::Vector2f uv(float x, float y) const { return {(x - x0_) * inv_texel_, (y - y0_) * inv_texel_}; }
  /// Bilinear sample at texel coordinates (clamped to the image), BGR in [0, 255].
  Eigen::Vector3f sample(float u, float v) const;
  /// Texture size for a scene, in texels (what a real atlas must have).
  static cv::Size size_for(const Scene& scene, const TextureOptions& options);

  /// Builds the micro-relief (slopes of a height map from the texture's fine
  /// detail and a little noise), which breaks highlights into wet-looking spots.
  void build_relief(double strength, std::uint64_t seed);
  /// The relief's slope (dh/dx, dh/dy, unitless) at texel coordinates; zero without relief.
  Eigen::Vector2f relief_slope(float u, float v) const {
    if (relief_.empty()) return Eigen::Vector2f::Zero();
    // Bilinear: close to the camera a texel spans several pixels.
    u = std::clamp(u, 0.0f, static_cast<float>(relief_.cols - 1) - 1e-3f);
    v = std::clamp(v, 0.0f, static_cast<float>(relief_.rows - 1) - 1e-3f);
    const int x = static_cast<int>(u), y = static_cast<int>(v);
    const float fx = u - x, fy = v - y;
    const cv::Vec2f* r0 = relief_.ptr<cv::Vec2f>(y) + x;
    const cv::Vec2f* r1 = relief_.ptr<cv::Vec2f>(y + 1) + x;
    const cv::Vec2f s = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
    return {s[0], s[1]};
  }

 private:
  void init_frame(const Scene& scene, const TextureOptions& options);
  cv::Mat organ_colours(const Scene& scene, const TextureOptions& options) const;
  cv::Mat image_;
  cv::Mat relief_;  ///< CV_32FC2 slopes, empty until build_relief
  float x0_ = 0, y0_ = 0, inv_texel_ = 1;
};

}  // namespace mspipe::synthetic
