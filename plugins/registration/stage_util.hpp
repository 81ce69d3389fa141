// Helpers shared by the registration stage adapters (header-only).
#pragma once

#include <limits>
#include <optional>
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

/// The result for clouds that cannot be registered because one is empty (a
/// SLAM map that never initialised): not converged, fitness 0, `init` passed
/// on, so the run goes on and downstream checks (a registration observer's
/// min_fitness) refuse it; nothing when both clouds have points.
inline std::optional<RegistrationResult> empty_cloud_result(const PointCloud& source, const PointCloud& target,
                                                            const Eigen::Isometry3d& init) {
  const bool source_empty = !source.points || source.points->empty();
  const bool target_empty = !target.points || target.points->empty();
  if (!source_empty && !target_empty) return std::nullopt;
  RegistrationResult r;
  r.transform = init;
  r.inlier_rmse = std::numeric_limits<double>::quiet_NaN();  // no inliers: no RMSE (0 would read as perfect)
  r.message = std::string(source_empty ? "the source" : "the target") + " cloud is empty: nothing to register";
  return r;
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
