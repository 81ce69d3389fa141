// ToF tool-tip estimation (thesis section 2.9.1, Table 2.5): a flat target is
// held perpendicular to the endoscope's axis at known distances from its tip;
// each ToF view gives a RANSAC plane, whose distance from the ToF centre is the
// measured distance and whose normal gives the orientation. Then
//   offset  = mean(measured - true)             (ToF centre to tool tip, along the axis)
//   fit     = measured ~ slope * true + intercept  (the thesis's first-order fit, 0.9587 D + 3.3)
//   rho     = mean latitude  = mean atan2(n_y, n_z)  (rotation about the ToF x axis, rad)
//   theta   = mean longitude = mean atan2(n_x, n_z)  (rotation about the ToF y axis, rad)
// n is the plane's unit normal oriented away from the ToF (n_z > 0). The tool
// tip in the ToF frame is offset * axis, axis the mean normal; T_tof_tip has
// that origin and z along the axis (x kept close to the ToF's x).
// Units: whatever the points are in (mm in the thesis), angles in rad.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

namespace mspipe::calibration {

struct PlaneFit {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, n_z >= 0 (away from the sensor)
  double distance = 0.0;                              ///< of the plane from the origin: n . p = distance
  std::size_t inliers = 0;
  double rms = 0.0;      ///< of the inliers' distances to the plane
  double max_abs = 0.0;  ///< largest inlier distance
};

struct RansacOptions {
  double threshold = 1.0;  ///< inlier distance, in the points' unit
  int iterations = 300;
  std::uint64_t seed = 1;
};

/// RANSAC plane, refined by least squares (SVD) on the inliers. Throws
/// std::invalid_argument for fewer than 3 points or no plane with 3 inliers.
PlaneFit fit_plane_ransac(const std::vector<Eigen::Vector3d>& points, const RansacOptions& options = {});

struct PlaneView {
  double true_distance = 0.0;  ///< of the target from the tool tip
  std::vector<Eigen::Vector3d> points;
};

struct TooltipView {
  double true_distance = 0.0;
  double measured_distance = 0.0;
  double rho = 0.0, theta = 0.0;
  PlaneFit plane;
};

struct TooltipCalibration {
  double offset = 0.0;  ///< mean(measured - true)
  double slope = 1.0, intercept = 0.0;
  double rho = 0.0, theta = 0.0;  ///< mean orientation (rad)
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Isometry3d T_tof_tip = Eigen::Isometry3d::Identity();
  std::vector<TooltipView> views;
  double fit_rms = 0.0;  ///< of measured - (slope true + intercept)
};

/// Needs at least 2 views at different distances (for the first-order fit);
/// throws std::invalid_argument otherwise or when a plane cannot be fitted.
TooltipCalibration calibrate_tooltip(const std::vector<PlaneView>& views, const RansacOptions& options = {});

}  // namespace mspipe::calibration
