// Peg-and-ring detection in a coloured point cloud (thesis section 4.1, its
// Fig. 4.2 algorithm): subsample, then for each colour segment the points by
// hue, split them into Euclidean clusters and fit each cluster with RANSAC.
// PCL 1.13 has no torus model, so a ring is a 3-D circle (SACMODEL_CIRCLE3D,
// inliers within the tube's radius of the circle) and a peg a cylinder
// (SACMODEL_CYLINDER, with normals); a cluster is whichever fits more of its
// points within that model's radius limits. A ring's circle is then refined
// by a least-squares torus fit (torus_fit.hpp), which removes the bias of
// seeing only the near half of its tube.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <Eigen/Core>

namespace mspipe::segmentation {

/// A colour class: hue interval in degrees (wrapping when min > max, e.g. red
/// 340..20) and minimum HSV saturation and value in [0, 1].
struct ColourClass {
  std::string name;
  double hue_min_deg = 0, hue_max_deg = 360;
  double min_saturation = 0.4;
  double min_value = 0.2;
  bool contains(const pcl::PointXYZRGB& p) const;
};

/// Red, green, blue and yellow (the FLS peg transfer colours).
std::vector<ColourClass> default_peg_ring_colours();

struct PegRingOptions {
  std::vector<ColourClass> colours = default_peg_ring_colours();
  double voxel_m = 0.001;              ///< subsampling voxel side; 0: none
  double cluster_tolerance_m = 0.003;  ///< Euclidean clustering distance
  int min_cluster_points = 40;
  double ring_radius_min_m = 0.004, ring_radius_max_m = 0.02;  ///< circle (ring centre line) radius
  double ring_distance_m = 0.0025;  ///< circle inlier distance: the ring's tube radius plus noise
  double peg_radius_min_m = 0.001, peg_radius_max_m = 0.008;
  double peg_distance_m = 0.0008;    ///< cylinder inlier distance
  double normal_radius_m = 0.003;    ///< neighbourhood of the normals the cylinder fit needs
  double min_inlier_fraction = 0.5;  ///< of a cluster, for either model
  int ransac_iterations = 500;
  bool refine_torus = true;  ///< least-squares torus fit after the circle

  std::string validate() const;
};

struct PegRingObject {
  enum class Kind { kRing, kPeg };
  Kind kind = Kind::kRing;
  std::string colour;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< ring: circle centre; peg: middle of its seen length
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   ///< unit; ring: circle normal; peg: cylinder axis
  double radius = 0.0;                               ///< ring: centre-line radius; peg: cylinder radius
  double length = 0.0;                               ///< peg: seen extent along the axis
  double tube_radius = 0.0;                          ///< ring, after the torus fit: its tube's radius
  int points = 0;                                    ///< of the cluster
  int inliers = 0;                                   ///< of the chosen model
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr cluster;    ///< the cluster's (subsampled) points
};

/// Finds the rings and/or pegs of every colour. Objects come sorted by colour
/// (in the options' order), then kind, then size. `known_pegs` (found in an
/// earlier cloud) are not searched again: a cluster lying on one of them (most
/// of its points within its radius plus peg_distance_m of its axis segment)
/// is skipped, so that a peg is never taken for a ring in the frames where
/// only rings are looked for.
std::vector<PegRingObject> detect_pegs_rings(const pcl::PointCloud<pcl::PointXYZRGB>& cloud,
                                             const PegRingOptions& options, bool rings, bool pegs,
                                             const std::vector<PegRingObject>& known_pegs = {});

/// The angle between two axes taken as lines (sign ignored), degrees.
double axis_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace mspipe::segmentation
