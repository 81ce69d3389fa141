// The synthetic laparoscopic scene: a pelvic cavity as a height field in world
// coordinates (x right, y towards the head, z up, metres) with organ bumps that
// carry the Table 7.1 labels, and the breathing motion of eq. 7.1.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "mspipe/payloads/mesh.hpp"

namespace mspipe::synthetic {

/// Breathing as in the thesis's eq. 7.1: every tissue vertex moves by
///   w(v) * a * sin(2 pi f t + phi + e)  along `direction`,
/// with w in [0, 1] (1 in the abdomen, 0 at the cavity walls) and e a phase
/// noise drawn per frame (std `phase_noise_std_rad`).
struct BreathingOptions {
  bool enabled = false;
  double rate_hz = 0.25;                     ///< 15 breaths per minute (typical 0.2-0.33 Hz)
  double amplitude_m = 0.004;                ///< a
  Eigen::Vector3d direction{0.0, 0.0, 1.0};  ///< normalised on use
  double phase_rad = 0.0;                    ///< phi
  double phase_noise_std_rad = 0.0;          ///< std of e
};

struct SceneOptions {
  double half_width_m = 0.10;  ///< x extent of the height field: [-w, w]
  double half_depth_m = 0.08;  ///< y extent: [-d, d]
  double spacing_m = 0.00125;  ///< grid spacing
  BreathingOptions breathing;
};

class Scene {
 public:
  explicit Scene(const SceneOptions& options);

  /// The analytic surface the mesh samples: height z at (x, y), metres.
  double height(double x, double y) const;
  /// The analytic label (Table 7.1 id) at (x, y).
  int label_at(double x, double y) const;
  /// Breathing weight w in [0, 1] at (x, y): 0 at the cavity walls.
  double breathing_weight(double x, double y) const;

  /// The undeformed tissue mesh (world frame, unit m) with per-vertex normals
  /// and labels: the pre-operative model.
  const TriangleMesh& mesh() const { return mesh_; }
  const std::vector<float>& weights() const { return weights_; }
  int grid_columns() const { return nx_; }
  int grid_rows() const { return ny_; }
  const SceneOptions& options() const { return options_; }
  double x_min() const { return -options_.half_width_m; }
  double y_min() const { return -options_.half_depth_m; }

  /// The breathing offset a*sin(2 pi f t + phi + phase_noise) * direction of
  /// a vertex with weight 1 (zero when breathing is off).
  Eigen::Vector3d breathing_offset(double t, double phase_noise) const;
  /// The deformed vertex positions at time t.
  void deform(double t, double phase_noise, std::vector<Eigen::Vector3f>& out) const;

 private:
  SceneOptions options_;
  int nx_ = 0, ny_ = 0;
  TriangleMesh mesh_;
  std::vector<float> weights_;
};

}  // namespace mspipe::synthetic
