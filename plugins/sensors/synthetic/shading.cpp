#include "shading.hpp"

namespace mspipe::synthetic {

ShadowMap::ShadowMap(const std::vector<Eigen::Vector3f>& vertices_camera, const std::vector<Eigen::Vector3i>& triangles,
                     const Eigen::Vector3f& light_camera, int width, int height, double hfov_deg)
    : light_(light_camera) {
  camera_.width = width;
  camera_.height = height;
  camera_.fx = camera_.fy = 0.5 * width / std::tan(0.5 * hfov_deg * M_PI / 180.0);
  camera_.cx = 0.5 * (width - 1);
  camera_.cy = 0.5 * (height - 1);
  std::vector<Eigen::Vector3f> v(vertices_camera.size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = vertices_camera[i] - light_camera;
  RasterBuffers rb;
  rasterize(camera_, v, triangles, rb, 0.001f);
  depth_ = rb.depth;
}

float ShadowMap::visibility(const Eigen::Vector3f& p_camera, const Eigen::Vector3f& n) const {
  Eigen::Vector3f q = p_camera - light_;
  // Off the surface towards the light by about a map texel: grazing surfaces do not shadow themselves.
  q += (n.dot(-q) >= 0 ? n : -n) * (0.0004f + 0.006f * q.norm());
  if (q.z() <= 0) return 1.0f;
  const double u = camera_.fx * q.x() / q.z() + camera_.cx, v = camera_.fy * q.y() / q.z() + camera_.cy;
  // A bias that grows with depth: the map's own texel size at that distance, so lit surfaces do not shadow themselves.
  const float bias = 0.001f + 0.01f * q.z();
  const auto lit = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= depth_.cols || y >= depth_.rows) return 1.0f;
    const float d = depth_.at<float>(y, x);
    return d <= 0 || q.z() <= d + bias ? 1.0f : 0.0f;
  };
  // Percentage-closer filtering: four bilinear taps half a texel off centre cover 3x3 texels, edges without stairs.
  float sum = 0;
  for (double dy : {-0.5, 0.5})
    for (double dx : {-0.5, 0.5}) {
      const double su = u + dx, sv = v + dy;
      const int x0 = static_cast<int>(std::floor(su)), y0 = static_cast<int>(std::floor(sv));
      const float fx = static_cast<float>(su - x0), fy = static_cast<float>(sv - y0);
      sum += (1 - fy) * ((1 - fx) * lit(x0, y0) + fx * lit(x0 + 1, y0)) +
             fy * ((1 - fx) * lit(x0, y0 + 1) + fx * lit(x0 + 1, y0 + 1));
    }
  return sum / 4.0f;
}

cv::Mat pixel_normals(const RasterBuffers& rb, const std::vector<Eigen::Vector3i>& triangles,
                      const std::vector<Eigen::Vector3f>& normals_camera) {
  cv::Mat out(rb.tri.size(), CV_32FC3, cv::Scalar::all(0));
  for (int y = 0; y < out.rows; ++y) {
    const int* ids = rb.tri.ptr<int>(y);
    const cv::Vec2f* bary = rb.bary.ptr<cv::Vec2f>(y);
    cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < out.cols; ++x) {
      if (ids[x] < 0) continue;
      const Eigen::Vector3i& t = triangles[static_cast<std::size_t>(ids[x])];
      const float w1 = bary[x][0], w2 = bary[x][1], w0 = 1.0f - w1 - w2;
      const Eigen::Vector3f n =
          (w0 * normals_camera[t[0]] + w1 * normals_camera[t[1]] + w2 * normals_camera[t[2]]).normalized();
      o[x] = cv::Vec3f(n.x(), n.y(), n.z());
    }
  }
  return out;
}

}  // namespace mspipe::synthetic
