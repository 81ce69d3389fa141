// Per-pixel lighting by the light on the endoscope's tip: Lambert diffuse and
// Blinn-Phong highlights evaluated for the light's own position (a few mm from
// the lens), so highlights slide over wet tissue and along metal shafts as the
// endoscope moves, and shadows of the instruments (a shadow map from the light).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "mspipe/payloads/camera_model.hpp"
#include "rasterizer.hpp"

namespace mspipe::synthetic {

struct ShadingOptions {
  bool enabled = true;                              ///< false: the per-vertex headlight of the ideal scene
  Eigen::Vector3d light_offset_m{0.0, 0.005, 0.0};  ///< the light's position in the camera frame
  bool shadows = true;
  double tissue_specular = 0.6;  ///< highlight strength of wet tissue
  double tissue_shininess = 90;  ///< Blinn-Phong exponent of wet tissue
  double relief = 0.8;           ///< micro-relief of the tissue that breaks highlights into spots (0: smooth)
};

struct SurfaceLook {
  float specular = 0.5f;  ///< strength
  float shininess = 40.0f;
};

struct Lighting {
  float diffuse = 0;   ///< Lambert term times the light's falloff
  float specular = 0;  ///< highlight, 0-1 (before the material's strength)
};

/// Light at `light` (camera frame) on a surface point p with unit normal n
/// (camera frame), seen from the origin; `n_specular` (the normal with the
/// micro-relief) shapes the highlight only, so relief glints without looking rough.
inline Lighting light_point(const Eigen::Vector3f& p, Eigen::Vector3f n, const Eigen::Vector3f& light,
                            const SurfaceLook& look, Eigen::Vector3f n_specular) {
  const Eigen::Vector3f to_light = light - p;
  const float dl = to_light.norm(), dv = p.norm();
  if (dl <= 0 || dv <= 0) return {};
  const Eigen::Vector3f l = to_light / dl, v = -p / dv;
  if (n.dot(v) < 0) n = -n, n_specular = -n_specular;  // the side the camera sees
  const float ndl = std::max(0.0f, n.dot(l));
  // The falloff of the ideal scene's headlight: bright close, floor far away.
  const float atten = std::clamp((0.08f / dl) * (0.08f / dl), 0.35f, 1.3f);
  Lighting out;
  out.diffuse = ndl * atten;
  const Eigen::Vector3f h = (l + v).normalized();
  const float ndh = n_specular.dot(h);
  // Below 0.7 the highlight is under 1e-3 for the exponents used (>= 22): skip the pow.
  out.specular = ndl > 0 && ndh > 0.7f ? std::pow(ndh, look.shininess) * std::min(atten, 1.0f) : 0.0f;
  return out;
}

/// Depth seen from the light (a wide pinhole at its position, the camera's
/// orientation): a point is lit when nothing lies nearer the light.
class ShadowMap {
 public:
  ShadowMap(const std::vector<Eigen::Vector3f>& vertices_camera, const std::vector<Eigen::Vector3i>& triangles,
            const Eigen::Vector3f& light_camera, int width = 320, int height = 240, double hfov_deg = 90);
  /// 0 (in shadow) to 1 (lit), averaged over about 3x3 map texels for soft edges;
  /// looked up a little off the surface along its normal n (no self-shadowing).
  float visibility(const Eigen::Vector3f& p_camera, const Eigen::Vector3f& n) const;

 private:
  CameraModel camera_;
  Eigen::Vector3f light_;
  cv::Mat depth_;
};

/// Per-pixel unit normals (camera frame, CV_32FC3) of a rasterised view from
/// interpolated vertex normals; zero where no triangle.
cv::Mat pixel_normals(const RasterBuffers& rb, const std::vector<Eigen::Vector3i>& triangles,
                      const std::vector<Eigen::Vector3f>& normals_camera);

}  // namespace mspipe::synthetic
