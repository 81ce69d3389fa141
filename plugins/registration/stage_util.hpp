// Helpers shared by the registration stage adapters (header-only).
#pragma once

#include <string>

#include "mspipe/payloads/point_cloud.hpp"
#include "mspipe/payloads/transform.hpp"
#include "mspipe/plugin.hpp"
#include "registration_result.hpp"

namespace mspipe::registration {

/// Reports a result's figures as `<node>.fitness`, `.inlier_rmse_mm`, ... and
/// warns (or fails the quality gate) when it did not converge.
inline void report_result(StageContext& ctx, const RegistrationResult& r, double mm_per_unit,
                          bool require_convergence) {
  ctx.metric("converged", r.converged ? 1.0 : 0.0);
  ctx.metric("fitness", r.fitness);
  ctx.metric("inlier_rmse_mm", r.inlier_rmse * mm_per_unit);
  ctx.metric("iterations", static_cast<double>(r.iterations));
  ctx.metric("correspondences", static_cast<double>(r.correspondences));
  ctx.metric("inliers", static_cast<double>(r.inliers));
  ctx.metric("seconds", r.seconds);
  ctx.metric("status", r.message);
  if (r.converged) {
    ctx.info(r.message);
    return;
  }
  const std::string why = "registration did not converge: " + r.message + " (the transform is not to be trusted)";
  ctx.warn(why);
  if (require_convergence) ctx.fail_quality_gate(why);
}

inline Transform to_transform(const RegistrationResult& r, const PointCloud& source, const PointCloud& target) {
  Transform t;
  t.T_to_from = r.transform;
  t.from_frame = source.frame;
  t.to_frame = target.frame;
  t.rmse = r.inlier_rmse;
  t.fitness = r.fitness;
  return t;
}

}  // namespace mspipe::registration
