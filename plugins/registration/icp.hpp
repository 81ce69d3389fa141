// Local refinement: point-to-plane (normals of the fixed cloud) or
// point-to-point ICP with convergence criteria and a maximum correspondence
// distance. Own Gauss-Newton / Umeyama steps over PCL's k-d tree, the
// correspondence search spread over the cores in fixed blocks (the result does
// not depend on the number of threads).
#pragma once

#include <optional>
#include <string>

#include "mspipe/payloads/point_cloud.hpp"
#include "registration_result.hpp"

namespace mspipe::registration {

enum class IcpMethod { kPointToPlane, kPointToPoint };
std::optional<IcpMethod> parse_icp_method(const std::string& name);  ///< "point_to_plane" | "point_to_point"

struct IcpOptions {
  IcpMethod method = IcpMethod::kPointToPlane;
  double max_correspondence_distance = 0.0;  ///< cloud unit, > 0: farther pairs are ignored
  int max_iterations = 50;
  double translation_tolerance = 1e-6;   ///< converged when an update moves less (cloud unit) ...
  double rotation_tolerance_deg = 1e-4;  ///< ... and rotates less than this
  double relative_mse_tolerance = 1e-6;  ///< or when the relative change of the MSE falls below this
  double inlier_distance = 0.0;          ///< for fitness / inlier RMSE; 0: max_correspondence_distance
  double min_fitness = 0.05;             ///< below it: not converged
  /// Aligns the target onto the source and inverts the result: for a target that is a partial view of a
  /// complete source, so that every moving point has a counterpart (no bias from the source's unseen parts).
  /// Fitness and inlier RMSE are then those of the target points. Point-to-plane then needs source normals.
  bool partial_target = false;
  /// Validation: nullopt, or the field, its value and the violated bound.
  std::string validate() const;
};

/// Refines `init` (T_target_source). Point-to-plane needs the normals of the fixed cloud (the target, or the
/// source with partial_target). Hitting max_iterations is reported as not converged.
RegistrationResult icp(const PointCloud& source, const PointCloud& target, const Eigen::Isometry3d& init,
                       const IcpOptions& options);

}  // namespace mspipe::registration
