// Preparing a cloud for registration: voxel grid, statistical outlier
// removal, normals oriented towards a viewpoint. Lengths are in the cloud's unit.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "mspipe/payloads/point_cloud.hpp"

namespace mspipe::registration {

struct PreprocessOptions {
  double voxel_size = 0.0;         ///< voxel edge; 0 keeps every point
  int outlier_neighbours = 20;     ///< statistical outlier removal: k; 0 disables it
  double outlier_std_ratio = 2.0;  ///< removes points whose mean k-NN distance exceeds mean + ratio * std
  double smoothing_radius = 0.0;   ///< moving least squares (order 2) smoothing radius; 0 disables it
  double normal_radius = 0.0;      ///< normal estimation radius; 0: 2 x voxel_size
  bool estimate_normals = true;    ///< false keeps the input's normals (when it has them)
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();  ///< normals are flipped to face it
  std::string validate() const;
};

struct PreprocessResult {
  PointCloud cloud;
  std::size_t input_points = 0;
  std::size_t after_voxel = 0;
  std::size_t after_outliers = 0;
  std::size_t without_normal = 0;  ///< dropped: too few neighbours for a normal
};

/// Voxel-grid downsampling: one point per occupied voxel at the centroid of its
/// points, with the mean colour, the mean normal and the majority label.
PointCloud voxel_downsample(const PointCloud& cloud, double voxel_size);
/// Statistical outlier removal (PCL), keeping labels aligned.
PointCloud remove_statistical_outliers(const PointCloud& cloud, int neighbours, double std_ratio);
/// Moving least squares smoothing (PCL, polynomial order 2, no resampling); labels follow their points.
PointCloud smooth_mls(const PointCloud& cloud, double radius);
/// Normals within `radius` (PCL, OMP), oriented towards `viewpoint`. Points
/// without a valid normal are dropped (their count goes to `dropped`).
PointCloud estimate_normals(const PointCloud& cloud, double radius, const Eigen::Vector3d& viewpoint,
                            std::size_t* dropped = nullptr);

/// Voxel grid, outlier removal, optional smoothing, normals, in that order. Throws std::invalid_argument on invalid
/// options.
PreprocessResult preprocess(const PointCloud& cloud, const PreprocessOptions& options);

}  // namespace mspipe::registration
