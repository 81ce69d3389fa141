// Kinematics of a patient-side arm with a remote centre of motion (RCM): the
// instrument shaft always passes through the trocar point, so the tool tip has
// three positioning joints and one roll (the thesis's assistant arm has "4
// degrees of freedom: three for the positioning of the end effector and one
// for the rotation of the grasper along the tool axis").
//
// Base frame: origin at the RCM, +z along the shaft at zero joints (into the
// patient). Joints q = (yaw, pitch, insertion, roll):
//   R_base_tool = Ry(yaw) Rx(pitch) Rz(roll), tip = insertion * (R_base_tool z axis).
// The tool frame's origin is the tip, its z axis points along the shaft away from the RCM.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Geometry>

namespace mspipe::tasks {

using Joints = Eigen::Vector4d;  ///< yaw, pitch (rad), insertion (m), roll (rad)

struct RcmArmLimits {
  Joints lower = Joints(-70.0 * M_PI / 180.0, -50.0 * M_PI / 180.0, 0.02, -175.0 * M_PI / 180.0);
  Joints upper = Joints(70.0 * M_PI / 180.0, 50.0 * M_PI / 180.0, 0.24, 175.0 * M_PI / 180.0);
  /// Names the joint and both bounds when lower >= upper, or yaw/pitch exceed +-89 deg (where the IK is unique).
  std::string validate() const;
};

/// "yaw", "pitch", "insertion", "roll".
const char* joint_name(int i);

class RcmArm {
 public:
  explicit RcmArm(RcmArmLimits limits = {});

  /// T_base_tool of joints q.
  static Eigen::Isometry3d forward(const Joints& q);
  /// The joints that put the tip at `tip` (base frame) with roll `roll`
  /// (unique for |yaw|, |pitch| < 90 deg); nullopt when they violate a limit,
  /// with `why` naming the joint, its value and the bound.
  std::optional<Joints> inverse(const Eigen::Vector3d& tip, double roll, std::string* why = nullptr) const;
  /// The same without the limits check (the point must not be the RCM itself).
  static Joints inverse_unchecked(const Eigen::Vector3d& tip, double roll);
  bool within_limits(const Joints& q, std::string* why = nullptr) const;
  Joints clamp(const Joints& q) const;
  const RcmArmLimits& limits() const { return limits_; }

 private:
  RcmArmLimits limits_;
};

}  // namespace mspipe::tasks
