// Hand-eye calibration AX=XB with every OpenCV 4.6 method: cv::calibrateHandEye
// (Tsai, Park, Horaud, Andreff, Daniilidis) and cv::calibrateRobotWorldHandEye
// (Shah, Li), with per-pose residuals and checks for degenerate motions.
//
// Frames: "base" is the fixed frame the hand is measured in (a robot base, or
// a tracked marker that carries the target), "hand" the moving frame
// (gripper, laparoscope marker), "camera" the camera on the hand and "target"
// the calibration board, fixed in the base frame. The solution X = T_hand_camera
// maps camera coordinates into the hand frame.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace mspipe::calibration {

enum class HandEyeMethod { kTsai, kPark, kHoraud, kAndreff, kDaniilidis, kShah, kLi };

const char* to_string(HandEyeMethod method);  ///< "tsai", "park", ..., "li"
std::optional<HandEyeMethod> parse_handeye_method(const std::string& name);
std::vector<HandEyeMethod> all_handeye_methods();

/// Too few poses, mismatched inputs or degenerate motions.
class HandEyeInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct HandEyeOptions {
  int min_poses = 3;
  /// Relative motions with a smaller rotation carry no information (nearly identical poses).
  double min_rotation_deg = 1.0;
  /// The rotation axes of the informative relative motions must spread at least this much.
  double min_axis_spread_deg = 5.0;

  std::string validate() const;
};

struct HandEyeResult {
  HandEyeMethod method = HandEyeMethod::kTsai;
  Eigen::Isometry3d T_hand_camera = Eigen::Isometry3d::Identity();  ///< X: camera -> hand
  /// The target in the base frame: solved by Shah/Li, the mean over poses for the others.
  Eigen::Isometry3d T_base_target = Eigen::Isometry3d::Identity();
  /// Per pose: how far T_base_hand_i X T_camera_target_i is from T_base_target.
  std::vector<double> residual_rotation_deg;
  std::vector<double> residual_translation;  ///< in the unit of the input translations
  double mean_rotation_deg = 0;
  double mean_translation = 0;
};

/// Throws HandEyeInputError when the poses cannot determine a hand-eye
/// (fewer than min_poses, all rotations about one axis, nearly identical poses).
void check_handeye_motion(const std::vector<Eigen::Isometry3d>& T_base_hand,
                          const std::vector<Eigen::Isometry3d>& T_camera_target, const HandEyeOptions& options);

/// Solves X from paired poses T_base_hand[i] (hand -> base) and T_camera_target[i] (target -> camera).
HandEyeResult solve_handeye(const std::vector<Eigen::Isometry3d>& T_base_hand,
                            const std::vector<Eigen::Isometry3d>& T_camera_target, HandEyeMethod method,
                            const HandEyeOptions& options = {});

/// Residuals of a given X (and T_base_target, estimated as the pose mean when null) over the poses.
void handeye_residuals(const std::vector<Eigen::Isometry3d>& T_base_hand,
                       const std::vector<Eigen::Isometry3d>& T_camera_target, HandEyeResult& result,
                       bool estimate_target);

/// Rotation angle of a^-1 b in degrees.
double rotation_difference_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

}  // namespace mspipe::calibration
