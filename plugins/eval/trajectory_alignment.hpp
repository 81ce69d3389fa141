// Alignment of an estimated trajectory to ground truth: none, rigid (SE(3),
// Horn/Umeyama without scale) or similarity (Sim(3), Umeyama with scale), as
// the TUM benchmark's evaluate_ate.py (and its scale variant) compute it.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mspipe::eval {

enum class Alignment { kNone, kSE3, kSim3 };

/// "none", "se3", "sim3".
const char* to_string(Alignment alignment);
/// The inverse of to_string(); nothing for an unknown name.
std::optional<Alignment> parse_alignment(std::string_view name);

/// x -> scale * rotation * x + translation.
struct Similarity3 {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1.0;

  Eigen::Vector3d apply(const Eigen::Vector3d& point) const { return scale * (rotation * point) + translation; }
  /// A camera-to-world pose moved into the target frame: the orientation is
  /// rotated, the position transformed (so relative translations scale by `scale`).
  Eigen::Isometry3d apply(const Eigen::Isometry3d& pose) const;
};

/// The transform minimising sum |T(model_i) - data_i|^2 over the columns
/// (model: the estimate's positions, data: ground truth's), via Eigen::umeyama.
/// kNone gives the identity. A unique answer needs at least 3 non-collinear columns.
Similarity3 align_positions(const Eigen::Matrix3Xd& model, const Eigen::Matrix3Xd& data, Alignment alignment);

}  // namespace mspipe::eval
