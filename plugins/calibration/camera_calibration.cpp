#include "camera_calibration.hpp"

#include <cmath>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>

namespace mspipe::calibration {
namespace {

void check_views(const ObjectViews& object, const ImageViews& image, const CameraCalibrationOptions& o,
                 const char* what) {
  if (object.size() != image.size()) {
    throw CalibrationInputError(std::string(what) + ": " + std::to_string(object.size()) + " object views but " +
                                std::to_string(image.size()) + " image views");
  }
  for (std::size_t i = 0; i < object.size(); ++i) {
    if (object[i].size() != image[i].size()) {
      throw CalibrationInputError(std::string(what) + ": view " + std::to_string(i) + " has " +
                                  std::to_string(object[i].size()) + " object points but " +
                                  std::to_string(image[i].size()) + " image points");
    }
    if (static_cast<int>(object[i].size()) < o.min_points_per_view) {
      throw CalibrationInputError(std::string(what) + ": view " + std::to_string(i) + " has only " +
                                  std::to_string(object[i].size()) +
                                  " points (min_points_per_view = " + std::to_string(o.min_points_per_view) + ")");
    }
  }
  if (static_cast<int>(object.size()) < o.min_views) {
    throw CalibrationInputError(std::string(what) + ": only " + std::to_string(object.size()) +
                                " usable views (min_views = " + std::to_string(o.min_views) + ")");
  }
}

std::vector<double> to_vector(const cv::Mat& m) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  return std::vector<double>(d.begin<double>(), d.end<double>());
}

}  // namespace

std::string CameraCalibrationOptions::validate() const {
  if (min_views < 2) return "min_views = " + std::to_string(min_views) + " is below the minimum 2";
  if (min_points_per_view < 4) {
    return "min_points_per_view = " + std::to_string(min_points_per_view) + " is below the minimum 4";
  }
  if (max_iterations < 1) return "max_iterations = " + std::to_string(max_iterations) + " is below the minimum 1";
  return {};
}

int CameraCalibrationOptions::flags() const {
  int f = 0;
  if (fix_k3) f |= cv::CALIB_FIX_K3;
  if (zero_tangential) f |= cv::CALIB_ZERO_TANGENT_DIST;
  if (fix_principal_point) f |= cv::CALIB_FIX_PRINCIPAL_POINT;
  if (rational) f |= cv::CALIB_RATIONAL_MODEL;
  return f;
}

CameraModel CameraCalibrationResult::model() const {
  CameraModel m;
  m.width = image_size.width;
  m.height = image_size.height;
  m.fx = K(0, 0);
  m.fy = K(1, 1);
  m.cx = K(0, 2);
  m.cy = K(1, 2);
  m.distortion_model = CameraModel::Distortion::kRadialTangential;
  m.distortion = D;
  return m;
}

Calibration StereoCalibrationResult::to_calibration() const {
  Calibration c;
  c.cameras = {left.model(), right.model()};
  // R, T map left to right: the right camera's pose in the left frame is the inverse.
  Eigen::Isometry3d right_from_left = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) right_from_left.linear()(r, k) = R(r, k);
    right_from_left.translation()(r) = T(r);
  }
  c.transforms["cam0_cam1"] = right_from_left.inverse();
  c.errors["rms_left_px"] = left.rms_px;
  c.errors["rms_right_px"] = right.rms_px;
  c.errors["rms_stereo_px"] = rms_px;
  return c;
}

double reprojection_rms(const std::vector<cv::Point3f>& object, const std::vector<cv::Point2f>& image,
                        const cv::Matx33d& K, const std::vector<double>& D, const cv::Vec3d& rvec,
                        const cv::Vec3d& tvec) {
  if (object.empty()) return 0;
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object, rvec, tvec, K, D, projected);
  double sum = 0;
  for (std::size_t i = 0; i < image.size(); ++i) {
    const cv::Point2f d = projected[i] - image[i];
    sum += static_cast<double>(d.dot(d));
  }
  return std::sqrt(sum / static_cast<double>(image.size()));
}

CameraCalibrationResult calibrate_camera(const ObjectViews& object, const ImageViews& image, cv::Size image_size,
                                         const CameraCalibrationOptions& options) {
  if (const auto problem = options.validate(); !problem.empty()) throw std::invalid_argument(problem);
  check_views(object, image, options, "camera calibration");
  if (image_size.width <= 0 || image_size.height <= 0) {
    throw CalibrationInputError("camera calibration: image size " + std::to_string(image_size.width) + "x" +
                                std::to_string(image_size.height) + " is empty");
  }
  CameraCalibrationResult r;
  r.image_size = image_size;
  cv::Mat K, D, std_intrinsics, std_extrinsics, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, options.max_iterations, 1e-9);
  try {
    r.rms_px = cv::calibrateCamera(object, image, image_size, K, D, rvecs, tvecs, std_intrinsics, std_extrinsics,
                                   per_view, options.flags(), criteria);
  } catch (const cv::Exception& e) {
    throw CalibrationInputError(std::string("camera calibration failed (degenerate views?): ") + e.what());
  }
  if (!std::isfinite(r.rms_px) || !cv::checkRange(K)) {
    throw CalibrationInputError("camera calibration diverged (degenerate views: all boards parallel?)");
  }
  K.convertTo(K, CV_64F);
  r.K = cv::Matx33d(K);
  r.D = to_vector(D);
  r.per_view_rms_px = to_vector(per_view);
  for (std::size_t i = 0; i < rvecs.size(); ++i) {
    r.rvecs.emplace_back(rvecs[i]);
    r.tvecs.emplace_back(tvecs[i]);
  }
  return r;
}

StereoCalibrationResult calibrate_stereo(const ObjectViews& object, const ImageViews& left, const ImageViews& right,
                                         const CameraCalibrationResult& left_camera,
                                         const CameraCalibrationResult& right_camera,
                                         const CameraCalibrationOptions& options) {
  if (const auto problem = options.validate(); !problem.empty()) throw std::invalid_argument(problem);
  check_views(object, left, options, "stereo calibration (left)");
  check_views(object, right, options, "stereo calibration (right)");
  if (left_camera.image_size != right_camera.image_size) {
    throw CalibrationInputError("stereo calibration: left and right image sizes differ");
  }
  StereoCalibrationResult s;
  s.left = left_camera;
  s.right = right_camera;
  cv::Mat K1(s.left.K), K2(s.right.K), D1(s.left.D, true), D2(s.right.D, true);
  cv::Mat R, T, E, F, per_view;
  int flags = options.flags();
  flags |= options.stereo_refine_intrinsics ? cv::CALIB_USE_INTRINSIC_GUESS : cv::CALIB_FIX_INTRINSIC;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, options.max_iterations, 1e-9);
  try {
    s.rms_px = cv::stereoCalibrate(object, left, right, K1, D1, K2, D2, left_camera.image_size, R, T, E, F, per_view,
                                   flags, criteria);
  } catch (const cv::Exception& e) {
    throw CalibrationInputError(std::string("stereo calibration failed: ") + e.what());
  }
  if (!std::isfinite(s.rms_px)) throw CalibrationInputError("stereo calibration diverged");
  s.left.K = cv::Matx33d(K1);
  s.right.K = cv::Matx33d(K2);
  s.left.D = to_vector(D1);
  s.right.D = to_vector(D2);
  s.R = cv::Matx33d(R);
  s.T = cv::Vec3d(T);
  for (int i = 0; i < per_view.rows; ++i) {
    const double a = per_view.at<double>(i, 0), b = per_view.at<double>(i, 1);
    s.per_view_rms_px.push_back(std::sqrt(0.5 * (a * a + b * b)));
  }
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K1, D1, K2, D2, left_camera.image_size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0);
  s.R1 = cv::Matx33d(R1);
  s.R2 = cv::Matx33d(R2);
  s.P1 = cv::Matx34d(P1);
  s.P2 = cv::Matx34d(P2);
  s.Q = cv::Matx44d(Q);
  return s;
}

}  // namespace mspipe::calibration
