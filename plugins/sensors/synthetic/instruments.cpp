#include "instruments.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

namespace mspipe::synthetic {
namespace {

void orthonormal_basis(const Eigen::Vector3d& d, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  const Eigen::Vector3d ref = std::abs(d.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  e1 = d.cross(ref).normalized();
  e2 = d.cross(e1);
}

int add_vertex(Geometry& g, const Eigen::Vector3d& p, const Eigen::Vector3d& n, std::uint8_t material) {
  g.vertices.push_back(p.cast<float>());
  g.normals.push_back(n.cast<float>());
  g.material.push_back(material);
  return static_cast<int>(g.vertices.size()) - 1;
}

/// A closed-ended cylinder from p0 to p1 with `rings` sections along it (so
/// that near-plane culling drops only short pieces) and a cap at p1.
void add_cylinder(Geometry& g, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius, int segments,
                  int rings, std::uint8_t material) {
  const Eigen::Vector3d d = (p1 - p0).normalized();
  Eigen::Vector3d e1, e2;
  orthonormal_basis(d, e1, e2);
  const int base = static_cast<int>(g.vertices.size());
  for (int r = 0; r <= rings; ++r) {
    const Eigen::Vector3d c = p0 + (p1 - p0) * (static_cast<double>(r) / rings);
    for (int s = 0; s < segments; ++s) {
      const double a = 2.0 * M_PI * s / segments;
      const Eigen::Vector3d n = std::cos(a) * e1 + std::sin(a) * e2;
      add_vertex(g, c + radius * n, n, material);
    }
  }
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const int a = base + r * segments + s, b = base + r * segments + (s + 1) % segments;
      g.triangles.emplace_back(a, b, b + segments);
      g.triangles.emplace_back(a, b + segments, a + segments);
    }
  }
  const int centre = add_vertex(g, p1, d, material);
  const int ring = static_cast<int>(g.vertices.size());
  for (int s = 0; s < segments; ++s) {
    const double a = 2.0 * M_PI * s / segments;
    add_vertex(g, p1 + radius * (std::cos(a) * e1 + std::sin(a) * e2), d, material);
  }
  for (int s = 0; s < segments; ++s) g.triangles.emplace_back(centre, ring + s, ring + (s + 1) % segments);
}

/// A box with flat-shaded faces: centre, unit axes and half extents.
void add_box(Geometry& g, const Eigen::Vector3d& c, const Eigen::Matrix3d& axes, const Eigen::Vector3d& half,
             std::uint8_t material) {
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {-1.0, 1.0}) {
      const Eigen::Vector3d n = sign * axes.col(axis);
      const Eigen::Vector3d u = axes.col((axis + 1) % 3) * half[(axis + 1) % 3];
      const Eigen::Vector3d v = axes.col((axis + 2) % 3) * half[(axis + 2) % 3];
      const Eigen::Vector3d f = c + n * half[axis];
      const int a = add_vertex(g, f - u - v, n, material);
      add_vertex(g, f + u - v, n, material);
      add_vertex(g, f + u + v, n, material);
      add_vertex(g, f - u + v, n, material);
      g.triangles.emplace_back(a, a + 1, a + 2);
      g.triangles.emplace_back(a, a + 2, a + 3);
    }
  }
}

// Two jaws (boxes of half extents `half`) opening by `opening` about the pivot,
// in the plane of the shaft direction d and e1, each `offset` off the shaft's axis.
void add_jaws(Geometry& g, const Eigen::Vector3d& pivot, const Eigen::Vector3d& d, const Eigen::Vector3d& e1,
              const Eigen::Vector3d& e2, double opening, double jaw_length, double offset,
              const Eigen::Vector3d& half) {
  for (double s : {-1.0, 1.0}) {
    const Eigen::Vector3d dj = std::cos(opening) * d + s * std::sin(opening) * e1;
    Eigen::Matrix3d axes;
    axes.col(0) = dj;
    axes.col(1) = e2;
    axes.col(2) = dj.cross(e2);
    add_box(g, pivot + 0.5 * jaw_length * dj + s * offset * axes.col(2), axes, half, Geometry::kJaw);
  }
}

}  // namespace

Instruments::Instruments(int count, std::uint64_t seed, const Scene& scene, double clearance_m, double spread)
    : scene_(&scene) {
  realistic_.enabled = false;
  std::mt19937_64 rng(seed * 0xD1B54A32D192ED03ull + 7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    InstrumentPath p;
    const double side = i % 2 == 0 ? -1.0 : 1.0;  // alternately from the left and the right
    const double angle = (side < 0 ? M_PI : 0.0) + side * (0.35 - 0.5 * u(rng)) + (i / 2) * 0.5;
    p.trocar = Eigen::Vector3d(0.11 * std::cos(angle), 0.09 * std::sin(angle) - 0.01, 0.13 + 0.02 * u(rng));
    p.centre = Eigen::Vector2d(side * (0.012 + 0.012 * u(rng)), -0.015 + 0.035 * u(rng));
    p.centre.x() *= spread;
    p.amplitude = Eigen::Vector2d(0.008 + 0.008 * u(rng), 0.008 + 0.008 * u(rng));
    p.omega = Eigen::Vector3d(0.5 + 0.6 * u(rng), 0.4 + 0.6 * u(rng), 1.5 + 1.5 * u(rng));
    p.phase = Eigen::Vector3d(2 * M_PI * u(rng), 2 * M_PI * u(rng), 2 * M_PI * u(rng));
    p.clearance_m = clearance_m + 0.006 * u(rng);
    paths_.push_back(p);
  }
}

Instruments::Instruments(int count, std::uint64_t seed, const Scene& scene, double clearance_m, double spread,
                         const RealisticToolOptions& realistic, const Eigen::Vector2d& view_centre)
    : scene_(&scene), realistic_(realistic) {
  // Its own stream: the ideal scene's paths stay as they were.
  std::mt19937_64 rng(seed * 0x9FB21C651E98DF25ull + 11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    InstrumentPath p;
    const double side = i % 2 == 0 ? -1.0 : 1.0;
    const double angle = (side < 0 ? M_PI : 0.0) + side * (0.45 - 0.6 * u(rng)) + (i / 2) * 0.6;
    p.trocar = Eigen::Vector3d(0.11 * std::cos(angle), 0.09 * std::sin(angle) - 0.01, 0.12 + 0.03 * u(rng));
    // Tips work around where the endoscope looks, up to a little past its centre, so that
    // shafts cross the view as in surgery (spread scales the offset).
    p.centre = view_centre + Eigen::Vector2d(side * spread * (-0.006 + 0.010 * u(rng)), -0.010 + 0.020 * u(rng));
    p.amplitude = Eigen::Vector2d(0.006 + 0.008 * u(rng), 0.005 + 0.008 * u(rng));
    p.omega = Eigen::Vector3d(0.5 + 0.7 * u(rng), 0.4 + 0.7 * u(rng), 1.5 + 1.5 * u(rng));
    p.phase = Eigen::Vector3d(2 * M_PI * u(rng), 2 * M_PI * u(rng), 2 * M_PI * u(rng));
    p.clearance_m = clearance_m + 0.006 * u(rng);
    paths_.push_back(p);
    styles_.push_back(u(rng) < 0.6 ? ToolStyle::kRobotic : ToolStyle::kLaparoscopic);
    entry_s_.push_back(i % 2 == 1 ? 0.3 + 0.7 * u(rng) + i / 2 : -1.0);
  }
}

Eigen::Vector3d Instruments::tip(int i, double t) const {
  const InstrumentPath& p = paths_[static_cast<std::size_t>(i)];
  if (realistic_.enabled) {
    const double x = p.centre.x() + p.amplitude.x() * std::sin(p.omega.x() * t + p.phase.x());
    const double y = p.centre.y() + p.amplitude.y() * std::sin(p.omega.y() * t + p.phase.y());
    // Rising towards the camera and back, then in and out along the shaft.
    const double lift = realistic_.height_amplitude_m * (0.5 + 0.5 * std::sin(0.45 * p.omega.y() * t + p.phase.z()));
    Eigen::Vector3d tip(x, y, scene_->height(x, y) + p.clearance_m + lift);
    const Eigen::Vector3d d = (tip - p.trocar).normalized();
    double retract = realistic_.depth_amplitude_m * (0.5 + 0.5 * std::sin(0.6 * p.omega.x() * t + p.phase.y()));
    const double entry = entry_s_[static_cast<std::size_t>(i)];
    if (entry >= 0) {
      // Before `entry` the tip waits well up the shaft, out of view; then it slides in.
      const double f = std::clamp((t - entry) / realistic_.entry_duration_s, 0.0, 1.0);
      retract += 0.09 * (1.0 - f * f * (3.0 - 2.0 * f));
    }
    return tip - retract * d;
  }
  const double x = p.centre.x() + p.amplitude.x() * std::sin(p.omega.x() * t + p.phase.x());
  const double y = p.centre.y() + p.amplitude.y() * std::sin(p.omega.y() * t + p.phase.y());
  const double z = scene_->height(x, y) + p.clearance_m + 0.003 * std::sin(0.7 * p.omega.x() * t + p.phase.y());
  return {x, y, z};
}

void add_instrument(Geometry& out, const Eigen::Vector3d& trocar, const Eigen::Vector3d& tip_pos, double opening) {
  const Eigen::Vector3d d = (tip_pos - trocar).normalized();
  const double jaw_length = 0.011;
  const Eigen::Vector3d pivot = tip_pos - jaw_length * d;
  add_cylinder(out, trocar, pivot, Instruments::kShaftRadius, 20, 24, Geometry::kShaft);
  // Two jaws opening and closing about the pivot, in the plane of d and e1.
  Eigen::Vector3d e1, e2;
  orthonormal_basis(d, e1, e2);
  add_jaws(out, pivot, d, e1, e2, opening, jaw_length, 0.0012, Eigen::Vector3d(0.5 * jaw_length, 0.0022, 0.0011));
}

namespace {

/// A realistic instrument: a shaft with texture coordinates (and a seam
/// column, so that the angle does not wrap inside a triangle), a cap, two jaws.
void add_realistic_instrument(Geometry& g, const Eigen::Vector3d& trocar, const Eigen::Vector3d& tip_pos,
                              double opening, double radius, std::uint8_t part) {
  const Eigen::Vector3d d = (tip_pos - trocar).normalized();
  const double jaw_length = radius * 2.6;
  const Eigen::Vector3d pivot = tip_pos - jaw_length * d;
  Eigen::Vector3d e1, e2;
  orthonormal_basis(d, e1, e2);
  const int segments = 28, rings = 32;
  const double length = (pivot - trocar).norm();
  const auto push_uv = [&](float s, float a) {
    g.uv.emplace_back(s, a);
    g.part.push_back(part);
  };
  const int base = static_cast<int>(g.vertices.size());
  for (int r = 0; r <= rings; ++r) {
    // Rings denser near the tip, where the markings are and the camera is close.
    const double f = static_cast<double>(r) / rings;
    const double s = length * (1.0 - f) * (1.0 - f);
    const Eigen::Vector3d c = pivot - s * d;
    for (int k = 0; k <= segments; ++k) {
      const double a = 2.0 * M_PI * k / segments;
      const Eigen::Vector3d n = std::cos(a) * e1 + std::sin(a) * e2;
      add_vertex(g, c + radius * n, n, Geometry::kShaft);
      push_uv(static_cast<float>(s), static_cast<float>(k) / segments);
    }
  }
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < segments; ++k) {
      const int a = base + r * (segments + 1) + k, b = a + 1;
      g.triangles.emplace_back(a, b, b + segments + 1);
      g.triangles.emplace_back(a, b + segments + 1, a + segments + 1);
    }
  const int first_jaw = static_cast<int>(g.vertices.size());
  const int centre = add_vertex(g, pivot, d, Geometry::kShaft);
  for (int k = 0; k < segments; ++k) {
    const double a = 2.0 * M_PI * k / segments;
    add_vertex(g, pivot + radius * (std::cos(a) * e1 + std::sin(a) * e2), d, Geometry::kShaft);
  }
  for (int k = 0; k < segments; ++k) g.triangles.emplace_back(centre, centre + 1 + k, centre + 1 + (k + 1) % segments);
  add_jaws(g, pivot, d, e1, e2, opening, jaw_length, 0.3 * radius,
           Eigen::Vector3d(0.5 * jaw_length, 0.55 * radius, 0.28 * radius));
  // The cap is metal like the clevis (s = 0); jaws carry s < 0.
  for (int v = first_jaw; v < static_cast<int>(g.vertices.size()); ++v)
    push_uv(g.material[static_cast<std::size_t>(v)] == Geometry::kJaw ? -1.0f : 0.0f, 0.0f);
}

}  // namespace

void Instruments::build(double t, Geometry& out) const {
  if (realistic_.enabled) {
    for (int i = 0; i < count(); ++i) {
      const InstrumentPath& p = paths_[static_cast<std::size_t>(i)];
      const double opening = (0.05 + 0.30 * (0.5 + 0.5 * std::sin(p.omega.z() * t + p.phase.z())));
      add_realistic_instrument(out, p.trocar, tip(i, t), opening, radius(i), static_cast<std::uint8_t>(i));
    }
    return;
  }
  for (int i = 0; i < count(); ++i) {
    const InstrumentPath& p = paths_[static_cast<std::size_t>(i)];
    const double opening = (0.05 + 0.30 * (0.5 + 0.5 * std::sin(p.omega.z() * t + p.phase.z())));  // rad
    add_instrument(out, p.trocar, tip(i, t), opening);
  }
}

}  // namespace mspipe::synthetic
