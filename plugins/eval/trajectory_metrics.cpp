#include "trajectory_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "trajectory_association.hpp"

namespace mspipe::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / M_PI;

std::string number(double value) {
  std::ostringstream ss;
  ss << value;
  return ss.str();
}

// The rotation angle of R in degrees, robust near 0 and 180 degrees.
double rotation_angle_deg(const Eigen::Matrix3d& R) {
  const double c = std::clamp((R.trace() - 1.0) * 0.5, -1.0, 1.0);
  const Eigen::Vector3d axis(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * axis.norm(), c) * kRadToDeg;
}

}  // namespace

const char* to_string(DeltaUnit unit) { return unit == DeltaUnit::kFrames ? "frames" : "seconds"; }

std::string TrajectoryEvalOptions::validate() const {
  if (!(max_difference_s > 0.0) || !std::isfinite(max_difference_s))
    return "max_difference_s = " + number(max_difference_s) + " must be > 0 (and finite)";
  if (!(rpe_delta > 0.0) || !std::isfinite(rpe_delta))
    return "rpe_delta = " + number(rpe_delta) + " must be > 0 (and finite)";
  if (rpe_unit == DeltaUnit::kFrames && (rpe_delta < 1.0 || rpe_delta != std::floor(rpe_delta)))
    return "rpe_delta = " + number(rpe_delta) + " must be a whole number >= 1 when rpe_unit is frames";
  return {};
}

double zero_motion_ate_rmse(const Trajectory& groundtruth) {
  const std::size_t n = groundtruth.poses.size();
  if (n < 2) return 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const StampedPose& p : groundtruth.poses) mean += p.T_world_camera.translation();
  mean /= static_cast<double>(n);
  double sum = 0.0;
  for (const StampedPose& p : groundtruth.poses) sum += (p.T_world_camera.translation() - mean).squaredNorm();
  return std::sqrt(sum / static_cast<double>(n));
}

ErrorStatistics error_statistics(std::vector<double> errors) {
  ErrorStatistics s;
  s.count = errors.size();
  if (errors.empty()) {
    s.rmse = s.mean = s.median = s.std = s.min = s.max = kNaN;
    return s;
  }
  const double n = static_cast<double>(errors.size());
  double sum = 0.0, sum_sq = 0.0;
  for (double e : errors) {
    sum += e;
    sum_sq += e * e;
  }
  s.rmse = std::sqrt(sum_sq / n);
  s.mean = sum / n;
  double var = 0.0;
  for (double e : errors) var += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(var / n);
  std::sort(errors.begin(), errors.end());
  const std::size_t mid = errors.size() / 2;
  s.median = errors.size() % 2 == 1 ? errors[mid] : 0.5 * (errors[mid - 1] + errors[mid]);
  s.min = errors.front();
  s.max = errors.back();
  return s;
}

TooFewMatches::TooFewMatches(std::size_t matched, double max_difference_s)
    : Error("only " + std::to_string(matched) + " poses associated within " + number(max_difference_s) +
            " s (at least " + std::to_string(kMinMatches) + " needed)"),
      matched_(matched) {}
TooFewMatches::~TooFewMatches() = default;

RelativePoseErrors relative_pose_errors(const std::vector<Eigen::Isometry3d>& groundtruth,
                                        const std::vector<Eigen::Isometry3d>& estimate,
                                        const std::vector<double>& timestamps, double delta, DeltaUnit unit) {
  if (groundtruth.size() != estimate.size() || timestamps.size() != estimate.size())
    throw std::invalid_argument("relative_pose_errors: ground truth, estimate and timestamps differ in length");
  RelativePoseErrors out;
  const std::size_t n = estimate.size();
  if (n < 2) return out;
  const auto add = [&](std::size_t i, std::size_t j) {
    const Eigen::Isometry3d gt_rel = groundtruth[i].inverse() * groundtruth[j];
    const Eigen::Isometry3d est_rel = estimate[i].inverse() * estimate[j];
    const Eigen::Isometry3d E = gt_rel.inverse() * est_rel;
    out.translation_m.push_back(E.translation().norm());
    out.rotation_deg.push_back(rotation_angle_deg(E.linear()));
  };
  if (unit == DeltaUnit::kFrames) {
    const auto d = static_cast<std::size_t>(delta);
    for (std::size_t i = 0; i + d < n; ++i) add(i, i + d);
    return out;
  }
  const double t_last = timestamps.back();
  for (std::size_t i = 0; i < n; ++i) {
    const double target = timestamps[i] + delta;
    if (target > t_last) break;
    // The closest timestamp to target: the first at or after it, or the one before.
    auto it = std::lower_bound(timestamps.begin(), timestamps.end(), target);
    std::size_t j = static_cast<std::size_t>(it - timestamps.begin());
    if (j == n || (j > 0 && target - timestamps[j - 1] <= timestamps[j] - target)) --j;
    if (j > i) add(i, j);
  }
  return out;
}

TrajectoryEvaluation evaluate_trajectory(const Trajectory& groundtruth, const Trajectory& estimate,
                                         const TrajectoryEvalOptions& options,
                                         const std::optional<EstimateSpan>& span) {
  if (const auto problem = options.validate(); !problem.empty()) throw std::invalid_argument(problem);
  std::vector<PosePair> pairs = associate(groundtruth, estimate, options.max_difference_s);
  if (pairs.size() < kMinMatches) throw TooFewMatches(pairs.size(), options.max_difference_s);
  // In the estimate's time order, for RPE and the per-pose outputs (associate()
  // sorts by ground truth; ATE and the alignment do not depend on the order).
  std::stable_sort(pairs.begin(), pairs.end(), [&](const PosePair& x, const PosePair& y) {
    return estimate.poses[x.second].timestamp < estimate.poses[y.second].timestamp;
  });

  TrajectoryEvaluation r;
  r.alignment = options.alignment;
  r.matched = pairs.size();

  const auto n = static_cast<Eigen::Index>(pairs.size());
  Eigen::Matrix3Xd model(3, n), data(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    model.col(k) = estimate.poses[pairs[k].second].T_world_camera.translation();
    data.col(k) = groundtruth.poses[pairs[k].first].T_world_camera.translation();
  }
  r.transform = align_positions(model, data, options.alignment);
  r.scale = r.transform.scale;

  std::vector<Eigen::Isometry3d> gt_poses, est_poses;
  gt_poses.reserve(pairs.size());
  est_poses.reserve(pairs.size());
  r.aligned_estimate.world_frame = groundtruth.world_frame;
  r.aligned_estimate.keyframes_only = estimate.keyframes_only;
  r.matched_groundtruth.world_frame = groundtruth.world_frame;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const StampedPose& e = estimate.poses[pairs[k].second];
    const StampedPose& g = groundtruth.poses[pairs[k].first];
    StampedPose aligned{e.timestamp, r.transform.apply(e.T_world_camera)};
    r.timestamps.push_back(e.timestamp);
    r.ate_errors.push_back((aligned.T_world_camera.translation() - g.T_world_camera.translation()).norm());
    r.aligned_estimate.poses.push_back(aligned);
    r.matched_groundtruth.poses.push_back(g);
    gt_poses.push_back(g.T_world_camera);
    est_poses.push_back(aligned.T_world_camera);
  }
  r.ate = error_statistics(r.ate_errors);

  RelativePoseErrors rpe = relative_pose_errors(gt_poses, est_poses, r.timestamps, options.rpe_delta, options.rpe_unit);
  r.rpe_translation = error_statistics(std::move(rpe.translation_m));
  r.rpe_rotation_deg = error_statistics(std::move(rpe.rotation_deg));

  // Tracked fraction: see the header for the definition.
  EstimateSpan s;
  if (span) {
    s = *span;
  } else {
    const auto [lo, hi] =
        std::minmax_element(estimate.poses.begin(), estimate.poses.end(),
                            [](const StampedPose& x, const StampedPose& y) { return x.timestamp < y.timestamp; });
    s = {lo->timestamp, hi->timestamp};
  }
  for (const StampedPose& g : groundtruth.poses)
    if (g.timestamp >= s.begin_s - options.max_difference_s && g.timestamp <= s.end_s + options.max_difference_s)
      ++r.groundtruth_in_span;
  r.tracked_fraction =
      r.groundtruth_in_span > 0 ? static_cast<double>(r.matched) / static_cast<double>(r.groundtruth_in_span) : 0.0;
  return r;
}

ViewReturn view_return(const Trajectory& groundtruth, const Trajectory& estimate, double return_s,
                       double max_difference_s) {
  std::vector<double> stamps;
  stamps.reserve(estimate.poses.size());
  for (const StampedPose& p : estimate.poses) stamps.push_back(p.timestamp);
  std::sort(stamps.begin(), stamps.end());
  const auto has_pose = [&](double t) {
    const auto it = std::lower_bound(stamps.begin(), stamps.end(), t - max_difference_s);
    return it != stamps.end() && *it <= t + max_difference_s;
  };
  std::vector<double> after;
  for (const StampedPose& g : groundtruth.poses)
    if (g.timestamp >= return_s) after.push_back(g.timestamp);
  std::sort(after.begin(), after.end());
  ViewReturn r;
  r.frames = after.size();
  for (std::size_t i = 0; i < after.size(); ++i) {
    if (!has_pose(after[i])) continue;
    ++r.posed;
    if (r.frames_to_pose < 0) {
      r.frames_to_pose = static_cast<long>(i);
      r.seconds_to_pose = after[i] - after.front();
    }
  }
  return r;
}

}  // namespace mspipe::eval
