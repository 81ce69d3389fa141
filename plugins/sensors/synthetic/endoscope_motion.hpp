// The endoscope's camera path: a rigid shaft held by a robot arm pivots about a
// remote centre of motion (RCM, the trocar) and slides along its own axis. The
// camera sits at the shaft's tip and looks along the shaft, so its optical axis
// always passes through the RCM (which lies behind the camera).
#pragma once

#include <Eigen/Geometry>

namespace mspipe::synthetic {

struct RcmMotionOptions {
  Eigen::Vector3d rcm{0.0, -0.05, 0.16};  ///< world, metres
  double tilt_deg = 12.0;                 ///< mean tilt of the shaft from vertical, towards +y
  double pivot_amplitude_deg = 8.0;       ///< yaw and pitch oscillation amplitudes about the RCM
  double roll_amplitude_deg = 5.0;        ///< rotation about the shaft
  double insertion_m = 0.075;             ///< mean distance RCM -> camera along the shaft
  double insertion_amplitude_m = 0.010;
  double period_s = 12.0;  ///< period of the pitch oscillation (the others are incommensurate)
  /// A withdrawal along the shaft over [withdrawal_start_s, withdrawal_end_s)
  /// by withdrawal_m (0: none): out over the first quarter, held the middle
  /// half, back in over the last quarter (smoothstep), the pivoting going on.
  double withdrawal_start_s = 0.0, withdrawal_end_s = 0.0, withdrawal_m = 0.0;
  /// A re-aiming of the shaft's tilt about the RCM by reaim_deg (0: none):
  /// turned over [reaim_start_s, reaim_end_s), held reaim_hold_s, turned back
  /// over reaim_back_s (smoothsteps), the pivoting going on.
  double reaim_start_s = 0.0, reaim_end_s = 0.0, reaim_hold_s = 0.0, reaim_back_s = 0.0, reaim_deg = 0.0;
};

class RcmMotion {
 public:
  explicit RcmMotion(const RcmMotionOptions& options) : options_(options) {}
  /// T_world_camera at time t (camera: x right, y down, z along the optical axis).
  Eigen::Isometry3d pose(double t) const;
  /// The unit shaft direction (RCM towards the tip) at time t.
  Eigen::Vector3d shaft_direction(double t) const;
  /// Distance RCM -> camera along the shaft at t (m; below 0: the tip is out of the body).
  double insertion(double t) const;
  /// How far a withdrawal has pulled the shaft back at t (m, >= 0).
  double withdrawal(double t) const;
  /// How far a re-aiming has turned the shaft at t (deg, >= 0).
  double reaim_deg(double t) const;
  const Eigen::Vector3d& rcm() const { return options_.rcm; }
  const RcmMotionOptions& options() const { return options_; }

 private:
  RcmMotionOptions options_;
};

}  // namespace mspipe::synthetic
