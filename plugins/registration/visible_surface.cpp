#include "visible_surface.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace mspipe::registration {

std::string VisibilityCamera::validate() const {
  if (!(fx > 0) || !(fy > 0)) return "focal lengths must be > 0";
  if (width < 1 || height < 1 || width > 16384 || height > 16384) return "image size must be in [1, 16384]";
  if (!(near >= 0) || !(depth_tolerance >= 0)) return "near and depth_tolerance must be >= 0";
  return {};
}

TriangleMesh visible_surface(const TriangleMesh& mesh, const VisibilityCamera& cam) {
  if (const auto problem = cam.validate(); !problem.empty()) throw std::invalid_argument(problem);
  if (mesh.triangles.empty()) throw std::invalid_argument("visible_surface needs a mesh with triangles");
  const Eigen::Isometry3d T_camera_model = cam.T_model_camera.inverse();
  const std::size_t n = mesh.vertices.size();
  std::vector<Eigen::Vector3d> proj(n);  // u, v, depth
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = T_camera_model * mesh.vertices[i].cast<double>();
    proj[i] = p.z() > 0 ? Eigen::Vector3d(cam.fx * p.x() / p.z() + cam.cx, cam.fy * p.y() / p.z() + cam.cy, p.z())
                        : Eigen::Vector3d(0, 0, -1);
  }
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> zbuf(static_cast<std::size_t>(cam.width) * cam.height, inf);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d &a = proj[t[0]], &b = proj[t[1]], &c = proj[t[2]];
    if (a.z() <= cam.near || b.z() <= cam.near || c.z() <= cam.near) continue;
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(cam.width - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(cam.height - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((b.x() - px) * (c.y() - py) - (b.y() - py) * (c.x() - px)) / area;
        const double w1 = ((c.x() - px) * (a.y() - py) - (c.y() - py) * (a.x() - px)) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        // Perspective-correct depth: interpolate 1/z.
        const double z = 1.0 / (w0 / a.z() + w1 / b.z() + w2 / c.z());
        float& cell = zbuf[static_cast<std::size_t>(y) * cam.width + x];
        cell = std::min(cell, static_cast<float>(z));
      }
  }
  std::vector<int> remap(n, -1);
  TriangleMesh out;
  out.frame = mesh.frame;
  out.unit = mesh.unit;
  out.label_names = mesh.label_names;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = proj[i];
    if (p.z() <= cam.near) continue;
    const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
    if (x < 0 || y < 0 || x >= cam.width || y >= cam.height) continue;
    // The vertex's own pixel and its neighbours: a vertex lies on triangle edges.
    float best = inf;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= cam.width || yy >= cam.height) continue;
        best = std::min(best, zbuf[static_cast<std::size_t>(yy) * cam.width + xx]);
      }
    const double tol = cam.depth_tolerance > 0 ? cam.depth_tolerance : 0.01 * p.z();
    if (std::isfinite(best) && p.z() > best + tol) continue;
    remap[i] = static_cast<int>(out.vertices.size());
    out.vertices.push_back(mesh.vertices[i]);
    if (mesh.normals.size() == n) out.normals.push_back(mesh.normals[i]);
    if (mesh.colours_rgb.size() == n) out.colours_rgb.push_back(mesh.colours_rgb[i]);
    if (mesh.labels.size() == n) out.labels.push_back(mesh.labels[i]);
  }
  for (const auto& t : mesh.triangles)
    if (remap[t[0]] >= 0 && remap[t[1]] >= 0 && remap[t[2]] >= 0)
      out.triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
  return out;
}

}  // namespace mspipe::registration
