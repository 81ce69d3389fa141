// Test helper: a smooth, tissue-like height field (random Gaussian bumps, mm)
// as a labelled triangle mesh, and partial noisy views of it with ground truth.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "model_io.hpp"
#include "mspipe/payloads/mesh.hpp"
#include "mspipe/payloads/point_cloud.hpp"

namespace mspipe::registration::testing {

struct Bump {
  double x, y, amplitude, sigma;
};

class HeightField {
 public:
  explicit HeightField(unsigned seed = 7, double half_size = 50.0) : half_(half_size) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> pos(-half_size, half_size), amp(-12.0, 15.0), sig(6.0, 18.0);
    for (int i = 0; i < 9; ++i) bumps_.push_back({pos(rng), pos(rng), amp(rng), sig(rng)});
  }
  double z(double x, double y) const {
    double h = 0.02 * x * x / half_ - 0.01 * x * y / half_;
    for (const Bump& b : bumps_)
      h += b.amplitude * std::exp(-((x - b.x) * (x - b.x) + (y - b.y) * (y - b.y)) / (2 * b.sigma * b.sigma));
    return h;
  }
  double half_size() const { return half_; }

  /// A grid mesh with `spacing` (mm); label 1 for x < 0, 2 otherwise.
  TriangleMesh mesh(double spacing) const {
    TriangleMesh m;
    const int n = static_cast<int>(std::round(2 * half_ / spacing)) + 1;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double x = -half_ + i * spacing, y = -half_ + j * spacing;
        m.vertices.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z(x, y)));
        m.labels.push_back(x < 0 ? 1 : 2);
      }
    for (int j = 0; j + 1 < n; ++j)
      for (int i = 0; i + 1 < n; ++i) {
        const int a = j * n + i;
        m.triangles.emplace_back(a, a + 1, a + n + 1);
        m.triangles.emplace_back(a, a + n + 1, a + n);
      }
    m.label_names = {"background", "left", "right"};
    m.unit = "mm";
    compute_vertex_normals(m);
    return m;
  }

 private:
  double half_;
  std::vector<Bump> bumps_;
};

struct View {
  PointCloud cloud;  // in the target frame
  Eigen::Isometry3d T_target_model;
  Eigen::Vector3d camera_in_target;
};

inline Eigen::Isometry3d random_pose(std::mt19937& rng, double max_angle_deg, double max_offset) {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0, 1);
  const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(u(rng) * max_angle_deg * M_PI / 180, axis).toRotationMatrix();
  T.translation() = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * u(rng) * max_offset;
  return T;
}

/// A rectangular window covering `fraction` of the surface, resampled on a
/// shifted grid with `spacing`, Gaussian noise `noise` (mm), moved by T.
inline View partial_view(const HeightField& f, std::mt19937& rng, double fraction, double spacing, double noise,
                         const Eigen::Isometry3d& T, bool labelled) {
  std::uniform_real_distribution<double> u(0, 1);
  const double size = 2 * f.half_size();
  const double aspect = 0.7 + 0.6 * u(rng);
  const double w = std::min(size, size * std::sqrt(fraction) * aspect);
  const double h = std::min(size, size * size * fraction / w);
  const double x0 = -f.half_size() + u(rng) * (size - w), y0 = -f.half_size() + u(rng) * (size - h);
  std::normal_distribution<double> g(0, noise);
  auto points = std::make_shared<PointCloud::Cloud>();
  View v;
  for (double y = y0 + 0.37 * spacing; y < y0 + h; y += spacing)
    for (double x = x0 + 0.41 * spacing; x < x0 + w; x += spacing) {
      const Eigen::Vector3d p = T * Eigen::Vector3d(x, y, f.z(x, y)) + Eigen::Vector3d(g(rng), g(rng), g(rng));
      PointCloud::Point q;
      q.x = static_cast<float>(p.x());
      q.y = static_cast<float>(p.y());
      q.z = static_cast<float>(p.z());
      q.r = q.g = q.b = 180;
      points->push_back(q);
      if (labelled) v.cloud.labels.push_back(x < 0 ? 1 : 2);
    }
  v.cloud.points = points;
  v.cloud.unit = "mm";
  v.cloud.frame = "camera";
  v.T_target_model = T;
  v.camera_in_target = T * Eigen::Vector3d(0, 0, 200);
  return v;
}

}  // namespace mspipe::registration::testing
