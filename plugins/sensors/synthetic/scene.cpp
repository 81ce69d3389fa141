#include "scene.hpp"

#include <algorithm>
#include <cmath>

#include "mspipe/payloads/surgical_labels.hpp"

namespace mspipe::synthetic {
namespace {

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

/// A smooth, compactly supported bump: H (1 - r^2)^2 inside the ellipse r < 1.
struct Bump {
  double cx, cy, rx, ry, h;
  int label;
  double r2(double x, double y) const {
    const double dx = (x - cx) / rx, dy = (y - cy) / ry;
    return dx * dx + dy * dy;
  }
  double value(double x, double y) const {
    const double r = r2(x, y);
    return r < 1.0 ? h * (1.0 - r) * (1.0 - r) : 0.0;
  }
};

/// A tube lying on the surface along a quadratic Bezier curve (ureters, vas deferens).
struct Tube {
  Eigen::Vector2d p0, p1, p2;
  double radius, h;
  int label;
  double distance(double x, double y) const {
    double best = 1e9;
    const Eigen::Vector2d p(x, y);
    for (int i = 0; i <= 32; ++i) {
      const double t = i / 32.0;
      const Eigen::Vector2d q = (1 - t) * (1 - t) * p0 + 2 * (1 - t) * t * p1 + t * t * p2;
      best = std::min(best, (q - p).squaredNorm());
    }
    return std::sqrt(best);
  }
  double value(double d) const {
    if (d >= radius) return 0.0;
    const double u = d / radius;
    return h * std::sqrt(1.0 - u * u);
  }
};

struct Anatomy {
  std::vector<Bump> bumps;  // later ones lie on top (label priority)
  std::vector<Tube> tubes;
  Anatomy() {
    const int bladder = surgical_label_id("bladder"), prostate = surgical_label_id("prostate");
    const int fat = surgical_label_id("fat"), bone = surgical_label_id("pelvic_bone");
    const int neck = surgical_label_id("bladder_neck");
    bumps = {
        {-0.062, -0.005, 0.012, 0.045, 0.012, bone},  // pelvic bones, left and right
        {0.062, -0.005, 0.012, 0.045, 0.012, bone},  {0.0, 0.032, 0.040, 0.032, 0.028, bladder},
        {0.0, 0.004, 0.016, 0.010, 0.010, neck},     {0.0, -0.018, 0.017, 0.015, 0.016, prostate},
        {0.004, -0.024, 0.013, 0.010, 0.008, fat},  // anterior prostatic fat, partly covering the prostate
        {-0.024, -0.030, 0.010, 0.008, 0.005, fat},
    };
    const int ureter = surgical_label_id("ureter"), vas = surgical_label_id("vas_deferens");
    tubes = {
        {{-0.060, 0.060}, {-0.045, 0.030}, {-0.022, 0.012}, 0.0025, 0.0022, ureter},
        {{0.060, 0.060}, {0.045, 0.028}, {0.022, 0.012}, 0.0025, 0.0022, ureter},
        {{-0.045, -0.010}, {-0.030, 0.000}, {-0.012, -0.006}, 0.0020, 0.0015, vas},
        {{0.045, -0.010}, {0.030, 0.000}, {0.012, -0.006}, 0.0020, 0.0015, vas},
    };
  }
};

const Anatomy& anatomy() {
  static const Anatomy a;
  return a;
}

/// Elliptic radius of the cavity: the walls rise beyond ~0.8.
double cavity_radius(double x, double y) { return std::hypot(x / 0.085, y / 0.07); }

}  // namespace

Scene::Scene(const SceneOptions& options) : options_(options) {
  nx_ = static_cast<int>(std::lround(2 * options_.half_width_m / options_.spacing_m)) + 1;
  ny_ = static_cast<int>(std::lround(2 * options_.half_depth_m / options_.spacing_m)) + 1;
  const double sx = 2 * options_.half_width_m / (nx_ - 1), sy = 2 * options_.half_depth_m / (ny_ - 1);
  mesh_.frame = "world";
  mesh_.unit = "m";
  mesh_.label_names = surgical_label_names();
  mesh_.vertices.reserve(static_cast<std::size_t>(nx_) * ny_);
  const double e = 1e-5;
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const double x = x_min() + i * sx, y = y_min() + j * sy;
      mesh_.vertices.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(height(x, y)));
      const double hx = (height(x + e, y) - height(x - e, y)) / (2 * e);
      const double hy = (height(x, y + e) - height(x, y - e)) / (2 * e);
      mesh_.normals.push_back(Eigen::Vector3d(-hx, -hy, 1.0).normalized().cast<float>());
      mesh_.labels.push_back(static_cast<std::uint16_t>(label_at(x, y)));
      weights_.push_back(static_cast<float>(breathing_weight(x, y)));
    }
  }
  for (int j = 0; j + 1 < ny_; ++j) {
    for (int i = 0; i + 1 < nx_; ++i) {
      const int a = j * nx_ + i, b = a + 1, c = a + nx_, d = c + 1;
      // Counter-clockwise seen from above (+z, outside of the tissue).
      mesh_.triangles.emplace_back(a, b, d);
      mesh_.triangles.emplace_back(a, d, c);
    }
  }
}

double Scene::height(double x, double y) const {
  const double q = cavity_radius(x, y);
  double z = 0.055 * smoothstep(0.75, 1.25, q);                 // cavity walls
  z += 0.0015 * std::sin(90.0 * x + 1.3) * std::sin(70.0 * y);  // gentle folds of the peritoneum
  const Anatomy& a = anatomy();
  for (const Bump& b : a.bumps) z += b.value(x, y);
  for (const Tube& t : a.tubes) z += t.value(t.distance(x, y));
  return z;
}

int Scene::label_at(double x, double y) const {
  const Anatomy& a = anatomy();
  for (const Tube& t : a.tubes)
    if (t.distance(x, y) < 0.85 * t.radius) return t.label;
  for (auto it = a.bumps.rbegin(); it != a.bumps.rend(); ++it)
    if (it->r2(x, y) < 0.8) return it->label;
  if (y < -0.038 && cavity_radius(x, y) < 0.85) return surgical_label_id("pelvic_floor");
  return surgical_label_id("background");
}

double Scene::breathing_weight(double x, double y) const {
  // Full motion in the abdomen (towards +y, the bladder), fading to zero at the walls.
  const double q = cavity_radius(x, y);
  const double wall = 1.0 - smoothstep(0.45, 0.85, q);
  const double abdomen = 0.6 + 0.4 * smoothstep(-0.05, 0.03, y);
  return wall * abdomen;
}

Eigen::Vector3d Scene::breathing_offset(double t, double phase_noise) const {
  const BreathingOptions& b = options_.breathing;
  if (!b.enabled || b.direction.norm() == 0.0) return Eigen::Vector3d::Zero();
  return b.amplitude_m * std::sin(2.0 * M_PI * b.rate_hz * t + b.phase_rad + phase_noise) * b.direction.normalized();
}

void Scene::deform(double t, double phase_noise, std::vector<Eigen::Vector3f>& out) const {
  const Eigen::Vector3f d = breathing_offset(t, phase_noise).cast<float>();
  out.resize(mesh_.vertices.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = mesh_.vertices[i] + weights_[i] * d;
}

}  // namespace mspipe::synthetic
