// A rigid or similarity transform between two named frames, with the quality
// figures of the estimate that produced it.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "mspipe/payload.hpp"

namespace mspipe {

struct Transform {
  /// Maps points in `from_frame` to `to_frame`: p_to = scale * R p_from + t.
  Eigen::Isometry3d T_to_from = Eigen::Isometry3d::Identity();
  double scale = 1.0;  ///< 1 for a rigid transform
  std::string from_frame;
  std::string to_frame;
  double rmse = std::nan("");     ///< of the estimate's inliers, in the frames' unit
  double fitness = std::nan("");  ///< fraction of inliers, when the estimator has one

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const {
    return scale * (T_to_from.linear() * p) + T_to_from.translation();
  }
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::Transform, "mspipe.Transform")
