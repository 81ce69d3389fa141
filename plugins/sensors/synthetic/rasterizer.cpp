#include "rasterizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mspipe::synthetic {
namespace {

struct Projected {
  double x, y, inv_z;
  bool valid;
};

inline double edge(const Projected& a, const Projected& b, double px, double py) {
  return (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
}

}  // namespace

void rasterize(const CameraModel& camera, const std::vector<Eigen::Vector3f>& vertices_camera,
               const std::vector<Eigen::Vector3i>& triangles, RasterBuffers& out, float near_m) {
  const int w = camera.width, h = camera.height;
  out.depth.create(h, w, CV_32FC1);
  out.depth.setTo(std::numeric_limits<float>::infinity());
  out.tri.create(h, w, CV_32SC1);
  out.tri.setTo(-1);
  out.bary.create(h, w, CV_32FC2);
  out.bary.setTo(cv::Scalar(0, 0));

  std::vector<Projected> p(vertices_camera.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d v = vertices_camera[i].cast<double>();
    if (v.z() < near_m) {
      p[i] = {0, 0, 0, false};
      continue;
    }
    p[i] = {camera.fx * v.x() / v.z() + camera.cx, camera.fy * v.y() / v.z() + camera.cy, 1.0 / v.z(), true};
  }

  // Bands of rows: each band walks every triangle and writes only its own rows.
  const int band = 16;
  const int bands = (h + band - 1) / band;
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    for (int b = range.start; b < range.end; ++b) {
      const int y_lo = b * band, y_hi = std::min(h, y_lo + band) - 1;
      for (std::size_t t = 0; t < triangles.size(); ++t) {
        const Eigen::Vector3i& tri = triangles[t];
        const Projected &a = p[tri[0]], &bb = p[tri[1]], &c = p[tri[2]];
        if (!a.valid || !bb.valid || !c.valid) continue;
        const double min_y = std::min({a.y, bb.y, c.y}), max_y = std::max({a.y, bb.y, c.y});
        const int r0 = std::max(y_lo, static_cast<int>(std::ceil(min_y)));
        const int r1 = std::min(y_hi, static_cast<int>(std::floor(max_y)));
        if (r0 > r1) continue;
        const double min_x = std::min({a.x, bb.x, c.x}), max_x = std::max({a.x, bb.x, c.x});
        const int c0 = std::max(0, static_cast<int>(std::ceil(min_x)));
        const int c1 = std::min(w - 1, static_cast<int>(std::floor(max_x)));
        if (c0 > c1) continue;
        const double area = edge(a, bb, c.x, c.y);
        if (std::abs(area) < 1e-12) continue;
        const double inv_area = 1.0 / area;
        for (int y = r0; y <= r1; ++y) {
          float* depth = out.depth.ptr<float>(y);
          int* ids = out.tri.ptr<int>(y);
          cv::Vec2f* bary = out.bary.ptr<cv::Vec2f>(y);
          for (int x = c0; x <= c1; ++x) {
            const double l0 = edge(bb, c, x, y) * inv_area;
            const double l1 = edge(c, a, x, y) * inv_area;
            const double l2 = 1.0 - l0 - l1;
            if (l0 < 0 || l1 < 0 || l2 < 0) continue;
            const double inv_z = l0 * a.inv_z + l1 * bb.inv_z + l2 * c.inv_z;
            const double z = 1.0 / inv_z;
            if (z >= depth[x]) continue;
            depth[x] = static_cast<float>(z);
            ids[x] = static_cast<int>(t);
            bary[x] = cv::Vec2f(static_cast<float>(l1 * bb.inv_z * z), static_cast<float>(l2 * c.inv_z * z));
          }
        }
      }
    }
  });
  // Empty pixels: depth 0 (the Frame convention for "no depth").
  cv::Mat empty = out.tri < 0;
  out.depth.setTo(0.0f, empty);
}

}  // namespace mspipe::synthetic
