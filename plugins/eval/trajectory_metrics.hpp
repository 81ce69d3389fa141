// Trajectory evaluation: absolute trajectory error (ATE) and relative pose
// error (RPE) of an estimate against ground truth, with the TUM RGB-D
// benchmark's conventions (Sturm et al., IROS 2012; evaluate_ate.py,
// evaluate_rpe.py), so the numbers compare with the literature.
//
//   TrajectoryEvalOptions options;
//   options.alignment = Alignment::kSim3;             // monocular: arbitrary scale
//   TrajectoryEvaluation r = evaluate_trajectory(groundtruth, estimate, options);
//   r.ate.rmse;  r.scale;  r.tracked_fraction;
//
// Conventions
// - Association: associate(groundtruth, estimate, max_difference_s)
//   (trajectory_association.hpp); only associated pairs are evaluated.
// - Alignment (trajectory_alignment.hpp): the estimate's associated positions
//   are aligned to ground truth's (none / SE(3) / Sim(3), Eigen::umeyama).
// - ATE: e_i = |s R p_i + t - q_i| (metres) over the pairs, p estimate, q ground
//   truth positions; rmse = sqrt(mean(e_i^2)), mean, median (mean of the middle
//   two for an even count), max.
// - RPE, on the associated pairs in time order, with P_i the aligned estimate
//   pose (Similarity3::apply, so Sim(3) scales relative translations) and Q_i
//   the ground-truth pose (camera-to-world):
//     E_i = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)
//   translation error |trans(E_i)| (m), rotation error angle(rot(E_i)) (deg);
//   the statistics are over all such i. j is chosen by the delta:
//     frames:  j = i + d (d a whole number >= 1, counted in associated pairs);
//     seconds: j = the pair whose estimate timestamp is closest to t_i + d, used
//              only when t_i + d <= t_last (the target lies in the trajectory)
//              and j > i.
//   This is evaluate_rpe.py's fixed-delta mode (its default 1 s) with the
//   pairs taken from the ATE association instead of its own nearest-stamp
//   look-ups, and without its random subsampling (max_pairs).
// - Tracked fraction = matched / N_gt, where matched is the number of
//   associated pairs (each is one estimate pose) and N_gt the number of
//   ground-truth poses with timestamp in [b - max_difference_s, e +
//   max_difference_s], [b, e] being the estimate's time span (first to last
//   estimate timestamp, including poses that were not tracked when the caller
//   passes that span, see EstimateSpan). It is in [0, 1]; note that it counts
//   ground-truth poses, so a ground truth recorded faster than the estimate
//   (TUM: 100 Hz vs 30 Hz) bounds it below 1 even when every frame is tracked.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "mspipe/error.hpp"
#include "mspipe/payloads/pose.hpp"
#include "trajectory_alignment.hpp"

namespace mspipe::eval {

enum class DeltaUnit { kFrames, kSeconds };

/// "frames", "seconds".
const char* to_string(DeltaUnit unit);

/// The fewest associated pairs an evaluation accepts.
inline constexpr std::size_t kMinMatches = 3;

struct TrajectoryEvalOptions {
  Alignment alignment = Alignment::kSE3;
  /// Association tolerance: |t_gt - t_est| < max_difference_s. Must be > 0.
  double max_difference_s = 0.02;
  /// RPE delta, in rpe_unit. Must be > 0; in frames a whole number >= 1.
  double rpe_delta = 1.0;
  DeltaUnit rpe_unit = DeltaUnit::kSeconds;

  /// The first violated constraint, naming the field, its value and the bound;
  /// nothing when the options are valid.
  std::string validate() const;
};

/// Statistics of a set of non-negative errors. All NaN when count is 0.
struct ErrorStatistics {
  std::size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;  ///< population standard deviation (as numpy.std)
  double min = 0.0;
  double max = 0.0;
};

ErrorStatistics error_statistics(std::vector<double> errors);

/// The ATE RMSE of an estimate that never moves (every pose at one point),
/// under se3 or sim3 alignment: the ground-truth positions' RMS distance to
/// their mean, where the alignment puts that point. An estimate whose ATE
/// exceeds this would have done better standing still (on the same frames).
/// 0 for fewer than two poses.
double zero_motion_ate_rmse(const Trajectory& groundtruth);

/// What an estimate did after the view came back at `return_s` (after a
/// tracking loss: issue 25): of the ground-truth poses stamped at or after it,
/// how many the estimate has (a pose within max_difference_s), and how many
/// ground-truth frames and seconds passed from the first of them until the
/// first one with a pose (-1: none has).
struct ViewReturn {
  std::size_t frames = 0;    ///< ground-truth poses at or after return_s
  std::size_t posed = 0;     ///< of them, with an estimate
  long frames_to_pose = -1;  ///< ground-truth frames from the return to the first posed one
  double seconds_to_pose = -1.0;
  double posed_fraction() const { return frames > 0 ? static_cast<double>(posed) / static_cast<double>(frames) : 0.0; }
};
ViewReturn view_return(const Trajectory& groundtruth, const Trajectory& estimate, double return_s,
                       double max_difference_s);

/// The estimate's time span for the tracked fraction, when it differs from its
/// poses' (a live stream whose untracked poses were dropped from `estimate`).
struct EstimateSpan {
  double begin_s = 0.0;
  double end_s = 0.0;
};

/// The result, a plain value.
struct TrajectoryEvaluation {
  Alignment alignment = Alignment::kSE3;
  /// Estimate -> ground-truth frame (identity for kNone).
  Similarity3 transform;
  double scale = 1.0;  ///< transform.scale: 1 unless kSim3
  std::size_t matched = 0;
  std::size_t groundtruth_in_span = 0;
  double tracked_fraction = 0.0;

  ErrorStatistics ate;               ///< metres
  ErrorStatistics rpe_translation;   ///< metres
  ErrorStatistics rpe_rotation_deg;  ///< degrees

  /// Per associated pair, in time order: estimate timestamp, the aligned
  /// estimate pose, the ground-truth pose and the ATE error.
  std::vector<double> timestamps;
  Trajectory aligned_estimate;
  Trajectory matched_groundtruth;
  std::vector<double> ate_errors;
};

/// Fewer than kMinMatches pairs associated.
class TooFewMatches : public Error {
 public:
  TooFewMatches(std::size_t matched, double max_difference_s);
  ~TooFewMatches() override;
  std::size_t matched() const { return matched_; }

 private:
  std::size_t matched_;
};

/// Associates, aligns and computes ATE, RPE, scale and tracked fraction.
/// Throws std::invalid_argument for invalid options (validate()'s message) and
/// TooFewMatches when fewer than kMinMatches pairs associate.
TrajectoryEvaluation evaluate_trajectory(const Trajectory& groundtruth, const Trajectory& estimate,
                                         const TrajectoryEvalOptions& options = {},
                                         const std::optional<EstimateSpan>& span = std::nullopt);

/// The relative pose errors E_i (see the header comment) of `estimate` against
/// `groundtruth`, equally long and pose-by-pose associated, with `timestamps`
/// (seconds, increasing) used for a delta in seconds. Returns translation
/// errors (m) and rotation errors (deg).
struct RelativePoseErrors {
  std::vector<double> translation_m;
  std::vector<double> rotation_deg;
};
RelativePoseErrors relative_pose_errors(const std::vector<Eigen::Isometry3d>& groundtruth,
                                        const std::vector<Eigen::Isometry3d>& estimate,
                                        const std::vector<double>& timestamps, double delta, DeltaUnit unit);

}  // namespace mspipe::eval
