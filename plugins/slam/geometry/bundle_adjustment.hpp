// Non-linear least squares with Ceres for the SLAM back end:
// - optimize_pose: one camera pose against fixed map points (tracking), with
//   ORB-SLAM's four rounds of robust optimisation and chi-square outlier
//   classification;
// - BundleAdjustment: cameras and points jointly (initial, local and global
//   BA), some cameras fixed, Huber loss, outliers reported;
// - PoseGraph: SE(3) or Sim(3) vertices with relative-pose edges (the
//   essential graph after a loop closure).
// Cameras are parameterised as T_camera_world; observations are undistorted
// pixels, optionally with the right-image u coordinate for stereo/RGB-D
// (u_r = u - bf / z), which makes the residual 3-dimensional.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/sim3.hpp"

namespace mspipe::slam {

struct PinholeIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double bf = 0;  ///< stereo baseline x fx (px m); 0 for monocular
};

struct Observation {
  int camera = 0;  ///< index into the problem's cameras (unused by optimize_pose)
  int point = 0;   ///< index into the problem's points
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  /// Right-image u (stereo, or RGB-D's virtual right image: u - bf / depth,
  /// negative for close points); NaN: monocular observation.
  double right_u = std::numeric_limits<double>::quiet_NaN();
  double inv_sigma2 = 1.0;  ///< information: 1 / level sigma^2
  /// Where the point is at this observation's time relative to the point
  /// being estimated (a breathing point's displacement, point_motion.hpp):
  /// the projected point is point + point_offset. Zero for static points.
  Eigen::Vector3d point_offset = Eigen::Vector3d::Zero();
};

struct PoseOptimizationOptions {
  int rounds = 4;
  int iterations_per_round = 10;
  double chi2_mono = 5.991;    ///< 2 dof, 95 %
  double chi2_stereo = 7.815;  ///< 3 dof, 95 %
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct PoseOptimizationResult {
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();
  std::vector<bool> inliers;  ///< per observation
  int num_inliers = 0;
};

/// `points_w[i]` is the map point of `observations[i]` (its `point` field is ignored).
/// ORB-SLAM's scheme: `rounds` Levenberg-Marquardt runs of
/// `iterations_per_round`, each on the observations classified as inliers by
/// the previous round (every observation is re-tested after each round, so
/// an outlier can come back); Huber loss (delta sqrt(chi2)) in all but the
/// last round; each round restarts from the initial pose. An observation whose point is behind the camera is an
/// outlier. Observations with a right_u (not NaN) need intrinsics.bf > 0. With fewer
/// than 3 inliers the initial pose is returned. Thread-safe (no shared state).
/// Throws std::invalid_argument for mismatched sizes or invalid values.
PoseOptimizationResult optimize_pose(const Eigen::Isometry3d& T_camera_world_init,
                                     const std::vector<Eigen::Vector3d>& points_w,
                                     const std::vector<Observation>& observations, const PinholeIntrinsics& intrinsics,
                                     const PoseOptimizationOptions& options = {});

struct BundleAdjustmentOptions {
  int max_iterations = 10;  ///< of the final pass (the only one without remove_outliers_and_refine)
  /// With remove_outliers_and_refine: iterations of the first, robust pass
  /// before the chi-square classification (ORB-SLAM: 5, then 10 without outliers).
  int first_pass_iterations = 5;
  double huber_mono = 2.447;               ///< sqrt(5.991), px
  double huber_stereo = 2.796;             ///< sqrt(7.815), px
  bool remove_outliers_and_refine = true;  ///< ORB-SLAM: second pass without chi-square outliers (and no loss)
  int num_threads = 1;
  double chi2_mono = 5.991;    ///< outlier bound of a monocular observation (2 dof, 95 %)
  double chi2_stereo = 7.815;  ///< outlier bound of a stereo observation (3 dof, 95 %)
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct BundleAdjustmentReport {
  bool usable = false;     ///< Ceres returned a usable solution (converged or ran out of iterations)
  bool converged = false;  ///< the last pass met Ceres' convergence tolerances
  double initial_cost = 0.0, final_cost = 0.0;
  int iterations = 0;
  std::vector<bool> outliers;  ///< per observation (in add order), chi-square test after optimisation
  int num_outliers = 0;
  std::string summary;
};

/// Cameras T_camera_world (quaternion manifold + translation), points in the
/// world frame, reprojection residuals whitened by sqrt(inv_sigma2), Huber
/// loss, Levenberg-Marquardt with a Schur solver (points eliminated first;
/// dense for up to 64 free cameras, sparse beyond). Camera and point indices
/// are the add order. An observation whose point starts behind its camera is
/// left out and reported as an outlier. Blocks without observations keep
/// their values. Not thread-safe; one instance per problem.
class BundleAdjustment {
 public:
  explicit BundleAdjustment(const PinholeIntrinsics& intrinsics) : intrinsics_(intrinsics) {}
  int add_camera(const Eigen::Isometry3d& T_camera_world, bool fixed);
  int add_point(const Eigen::Vector3d& p_w, bool fixed = false);
  /// Throws std::invalid_argument for an unknown camera or point index, a
  /// non-positive inv_sigma2, or a stereo observation without intrinsics.bf.
  void add_observation(const Observation& observation);
  BundleAdjustmentReport solve(const BundleAdjustmentOptions& options = {});
  Eigen::Isometry3d camera(int index) const;
  Eigen::Vector3d point(int index) const;
  std::size_t num_cameras() const { return cameras_.size(); }
  std::size_t num_points() const { return points_.size(); }

 private:
  struct CameraBlock {
    double pose[7];  // qx qy qz qw (Eigen order), tx ty tz: one Ceres block
    bool fixed;
  };
  struct PointBlock {
    double p[3];
    bool fixed;
  };
  PinholeIntrinsics intrinsics_;
  std::vector<CameraBlock> cameras_;
  std::vector<PointBlock> points_;
  std::vector<Observation> observations_;
};

struct PoseGraphOptions {
  int max_iterations = 20;
  bool sim3 = true;  ///< Sim(3) vertices (monocular); false: SE(3)
  int num_threads = 1;
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

/// Vertices are T_camera_world (as Sim3 with s = 1 for SE(3)); an edge holds
/// the measured relative transform S_i_j = S_i_w * S_j_w^-1 and a weight.
/// The residual of an edge is sqrt(weight) * (rotation vector, translation,
/// log scale) of S_i_j_measured^-1 * S_i_w * S_j_w^-1, so a weight acts as
/// an information scale. With options.sim3 false each vertex's log-scale is
/// held constant (SE(3) optimisation). Vertices without edges keep their
/// values. Not thread-safe; one instance per problem.
class PoseGraph {
 public:
  /// Throws std::invalid_argument for a non-positive or non-finite scale.
  int add_vertex(const Sim3& S_camera_world, bool fixed);
  /// Throws std::invalid_argument for unknown vertices, i == j, weight <= 0
  /// or a non-positive scale.
  void add_edge(int i, int j, const Sim3& S_i_j, double weight = 1.0);
  /// Returns the final cost; throws std::runtime_error if Ceres fails.
  double optimize(const PoseGraphOptions& options = {});
  Sim3 vertex(int index) const;
  std::size_t num_vertices() const { return vertices_.size(); }

 private:
  struct Vertex {
    double pose[7];  // qx qy qz qw, tx ty tz
    double log_s;
    bool fixed;
  };
  struct Edge {
    int i, j;
    Sim3 S_i_j;
    double weight;
  };
  std::vector<Vertex> vertices_;
  std::vector<Edge> edges_;
};

}  // namespace mspipe::slam
