#include "handeye_methods.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>

namespace mspipe::calibration {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

cv::Mat rotation_mat(const Eigen::Isometry3d& T) {
  cv::Mat R(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R.at<double>(r, c) = T.linear()(r, c);
  }
  return R;
}

cv::Mat translation_mat(const Eigen::Isometry3d& T) {
  cv::Mat t(3, 1, CV_64F);
  for (int r = 0; r < 3; ++r) t.at<double>(r) = T.translation()(r);
  return t;
}

Eigen::Isometry3d to_isometry(const cv::Mat& R, const cv::Mat& t) {
  cv::Mat R64, t64;
  R.convertTo(R64, CV_64F);
  t.convertTo(t64, CV_64F);
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = R64.at<double>(r, c);
  }
  // Re-orthonormalise (some solvers return a slightly non-orthogonal matrix).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d rot = svd.matrixU() * svd.matrixV().transpose();
  if (rot.determinant() < 0) {
    Eigen::Matrix3d u = svd.matrixU();
    u.col(2) *= -1;
    rot = u * svd.matrixV().transpose();
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rot;
  T.translation() = Eigen::Vector3d(t64.at<double>(0), t64.at<double>(1), t64.at<double>(2));
  return T;
}

bool finite(const Eigen::Isometry3d& T) { return T.matrix().allFinite(); }

}  // namespace

const char* to_string(HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kTsai:
      return "tsai";
    case HandEyeMethod::kPark:
      return "park";
    case HandEyeMethod::kHoraud:
      return "horaud";
    case HandEyeMethod::kAndreff:
      return "andreff";
    case HandEyeMethod::kDaniilidis:
      return "daniilidis";
    case HandEyeMethod::kShah:
      return "shah";
    case HandEyeMethod::kLi:
      return "li";
  }
  return "?";
}

std::optional<HandEyeMethod> parse_handeye_method(const std::string& name) {
  for (HandEyeMethod m : all_handeye_methods()) {
    if (name == to_string(m)) return m;
  }
  return std::nullopt;
}

std::vector<HandEyeMethod> all_handeye_methods() {
  return {HandEyeMethod::kTsai,       HandEyeMethod::kPark, HandEyeMethod::kHoraud, HandEyeMethod::kAndreff,
          HandEyeMethod::kDaniilidis, HandEyeMethod::kShah, HandEyeMethod::kLi};
}

std::string HandEyeOptions::validate() const {
  std::ostringstream ss;
  if (min_poses < 3) {
    ss << "min_poses = " << min_poses << " is below the minimum 3 (AX=XB needs two independent motions)";
  } else if (!(min_rotation_deg >= 0 && min_rotation_deg < 90)) {
    ss << "min_rotation_deg = " << min_rotation_deg << " is outside [0, 90)";
  } else if (!(min_axis_spread_deg >= 0 && min_axis_spread_deg < 90)) {
    ss << "min_axis_spread_deg = " << min_axis_spread_deg << " is outside [0, 90)";
  } else {
    return {};
  }
  return ss.str();
}

double rotation_difference_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Matrix3d d = a.linear().transpose() * b.linear();
  const double c = std::clamp(0.5 * (d.trace() - 1.0), -1.0, 1.0);
  return std::acos(c) * kRadToDeg;
}

void check_handeye_motion(const std::vector<Eigen::Isometry3d>& T_base_hand,
                          const std::vector<Eigen::Isometry3d>& T_camera_target, const HandEyeOptions& options) {
  if (const auto problem = options.validate(); !problem.empty()) throw std::invalid_argument(problem);
  if (T_base_hand.size() != T_camera_target.size()) {
    throw HandEyeInputError("hand-eye: " + std::to_string(T_base_hand.size()) + " hand poses but " +
                            std::to_string(T_camera_target.size()) + " camera-to-target poses");
  }
  if (static_cast<int>(T_base_hand.size()) < options.min_poses) {
    throw HandEyeInputError("hand-eye: only " + std::to_string(T_base_hand.size()) +
                            " poses (min_poses = " + std::to_string(options.min_poses) + ")");
  }
  for (std::size_t i = 0; i < T_base_hand.size(); ++i) {
    if (!finite(T_base_hand[i]) || !finite(T_camera_target[i])) {
      throw HandEyeInputError("hand-eye: pose " + std::to_string(i) + " is not finite");
    }
  }
  // Rotation axes of the relative hand motions that rotate enough.
  std::vector<Eigen::Vector3d> axes;
  for (std::size_t i = 0; i < T_base_hand.size(); ++i) {
    for (std::size_t j = i + 1; j < T_base_hand.size(); ++j) {
      const Eigen::AngleAxisd aa((T_base_hand[i].linear().transpose() * T_base_hand[j].linear()).eval());
      if (aa.angle() * kRadToDeg >= options.min_rotation_deg) axes.push_back(aa.axis());
    }
  }
  if (axes.size() < 2) {
    throw HandEyeInputError("hand-eye: degenerate motions: fewer than two pose pairs rotate by at least " +
                            std::to_string(options.min_rotation_deg) + " deg (nearly identical poses)");
  }
  double spread = 0;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    for (std::size_t j = i + 1; j < axes.size(); ++j) {
      const double c = std::min(1.0, std::abs(axes[i].dot(axes[j])));
      spread = std::max(spread, std::acos(c) * kRadToDeg);
    }
  }
  if (spread < options.min_axis_spread_deg) {
    std::ostringstream ss;
    ss << "hand-eye: degenerate motions: every relative rotation is about the same axis (axes spread " << spread
       << " deg < min_axis_spread_deg = " << options.min_axis_spread_deg
       << "): the translation along it is unobservable";
    throw HandEyeInputError(ss.str());
  }
}

void handeye_residuals(const std::vector<Eigen::Isometry3d>& T_base_hand,
                       const std::vector<Eigen::Isometry3d>& T_camera_target, HandEyeResult& r, bool estimate_target) {
  std::vector<Eigen::Isometry3d> targets;
  for (std::size_t i = 0; i < T_base_hand.size(); ++i) {
    targets.push_back(T_base_hand[i] * r.T_hand_camera * T_camera_target[i]);
  }
  if (estimate_target && !targets.empty()) {
    // Chordal mean of the rotations, arithmetic mean of the translations.
    Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    for (const auto& T : targets) {
      sum += T.linear();
      t += T.translation();
    }
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d u = svd.matrixU();
    if ((u * svd.matrixV().transpose()).determinant() < 0) u.col(2) *= -1;
    r.T_base_target = Eigen::Isometry3d::Identity();
    r.T_base_target.linear() = u * svd.matrixV().transpose();
    r.T_base_target.translation() = t / static_cast<double>(targets.size());
  }
  r.residual_rotation_deg.clear();
  r.residual_translation.clear();
  r.mean_rotation_deg = r.mean_translation = 0;
  for (const auto& T : targets) {
    r.residual_rotation_deg.push_back(rotation_difference_deg(r.T_base_target, T));
    r.residual_translation.push_back((T.translation() - r.T_base_target.translation()).norm());
    r.mean_rotation_deg += r.residual_rotation_deg.back();
    r.mean_translation += r.residual_translation.back();
  }
  if (!targets.empty()) {
    r.mean_rotation_deg /= static_cast<double>(targets.size());
    r.mean_translation /= static_cast<double>(targets.size());
  }
}

HandEyeResult solve_handeye(const std::vector<Eigen::Isometry3d>& T_base_hand,
                            const std::vector<Eigen::Isometry3d>& T_camera_target, HandEyeMethod method,
                            const HandEyeOptions& options) {
  check_handeye_motion(T_base_hand, T_camera_target, options);
  HandEyeResult r;
  r.method = method;
  try {
    if (method == HandEyeMethod::kShah || method == HandEyeMethod::kLi) {
      // World = target, base = base, gripper = hand.
      std::vector<cv::Mat> R_world2cam, t_world2cam, R_base2gripper, t_base2gripper;
      for (std::size_t i = 0; i < T_base_hand.size(); ++i) {
        R_world2cam.push_back(rotation_mat(T_camera_target[i]));
        t_world2cam.push_back(translation_mat(T_camera_target[i]));
        const Eigen::Isometry3d hand_base = T_base_hand[i].inverse();
        R_base2gripper.push_back(rotation_mat(hand_base));
        t_base2gripper.push_back(translation_mat(hand_base));
      }
      cv::Mat R_base2world, t_base2world, R_gripper2cam, t_gripper2cam;
      cv::calibrateRobotWorldHandEye(
          R_world2cam, t_world2cam, R_base2gripper, t_base2gripper, R_base2world, t_base2world, R_gripper2cam,
          t_gripper2cam,
          method == HandEyeMethod::kShah ? cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH : cv::CALIB_ROBOT_WORLD_HAND_EYE_LI);
      r.T_hand_camera = to_isometry(R_gripper2cam, t_gripper2cam).inverse();
      r.T_base_target = to_isometry(R_base2world, t_base2world).inverse();
      handeye_residuals(T_base_hand, T_camera_target, r, false);
    } else {
      std::vector<cv::Mat> R_gripper2base, t_gripper2base, R_target2cam, t_target2cam;
      for (std::size_t i = 0; i < T_base_hand.size(); ++i) {
        R_gripper2base.push_back(rotation_mat(T_base_hand[i]));
        t_gripper2base.push_back(translation_mat(T_base_hand[i]));
        R_target2cam.push_back(rotation_mat(T_camera_target[i]));
        t_target2cam.push_back(translation_mat(T_camera_target[i]));
      }
      cv::HandEyeCalibrationMethod m = cv::CALIB_HAND_EYE_TSAI;
      if (method == HandEyeMethod::kPark) m = cv::CALIB_HAND_EYE_PARK;
      if (method == HandEyeMethod::kHoraud) m = cv::CALIB_HAND_EYE_HORAUD;
      if (method == HandEyeMethod::kAndreff) m = cv::CALIB_HAND_EYE_ANDREFF;
      if (method == HandEyeMethod::kDaniilidis) m = cv::CALIB_HAND_EYE_DANIILIDIS;
      cv::Mat R, t;
      cv::calibrateHandEye(R_gripper2base, t_gripper2base, R_target2cam, t_target2cam, R, t, m);
      r.T_hand_camera = to_isometry(R, t);
      handeye_residuals(T_base_hand, T_camera_target, r, true);
    }
  } catch (const cv::Exception& e) {
    throw HandEyeInputError(std::string("hand-eye (") + to_string(method) + ") failed: " + e.what());
  }
  if (!finite(r.T_hand_camera) || !finite(r.T_base_target)) {
    throw HandEyeInputError(std::string("hand-eye (") + to_string(method) + ") gave a non-finite solution");
  }
  return r;
}

}  // namespace mspipe::calibration
