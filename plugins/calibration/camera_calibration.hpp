// Mono and stereo Zhang calibration (cv::calibrateCamera, cv::stereoCalibrate)
// on already detected views, with per-view reprojection errors.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "mspipe/payloads/calibration.hpp"
#include "mspipe/payloads/camera_model.hpp"

namespace mspipe::calibration {

/// Views that cannot be calibrated (too few views or points, degenerate input).
class CalibrationInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CameraCalibrationOptions {
  int min_views = 3;             ///< usable views needed (each with min_points_per_view points)
  int min_points_per_view = 6;   ///< points a view needs to count as usable
  bool fix_k3 = false;           ///< estimate only k1 k2 p1 p2 (k3 = 0)
  bool zero_tangential = false;  ///< p1 = p2 = 0
  bool fix_principal_point = false;
  bool rational = false;  ///< CALIB_RATIONAL_MODEL (k4 k5 k6)
  /// Stereo: refine the intrinsics jointly with R, T (else they are fixed at the mono results).
  bool stereo_refine_intrinsics = false;
  int max_iterations = 100;

  /// A description naming the field, its value and the bound it violates; nothing when valid.
  std::string validate() const;
  int flags() const;
};

/// One camera's calibration. Extrinsics map board points into the camera (x_cam = R(rvec) x_board + tvec).
struct CameraCalibrationResult {
  cv::Size image_size;
  cv::Matx33d K = cv::Matx33d::eye();
  std::vector<double> D;  ///< OpenCV order k1 k2 p1 p2 k3
  double rms_px = 0;
  std::vector<double> per_view_rms_px;
  std::vector<cv::Vec3d> rvecs, tvecs;

  CameraModel model() const;
};

struct StereoCalibrationResult {
  CameraCalibrationResult left, right;  ///< intrinsics as used by the stereo solution
  cv::Matx33d R = cv::Matx33d::eye();   ///< left-camera point x is R x + T in the right camera
  cv::Vec3d T;
  double rms_px = 0;
  std::vector<double> per_view_rms_px;  ///< per pair, the RMS over both images
  cv::Matx33d R1, R2;                   ///< rectification (cv::stereoRectify)
  cv::Matx34d P1, P2;
  cv::Matx44d Q;

  /// The rig as a Calibration: cameras {left, right}, transforms["cam0_cam1"], errors rms_*_px.
  Calibration to_calibration() const;
};

using ObjectViews = std::vector<std::vector<cv::Point3f>>;
using ImageViews = std::vector<std::vector<cv::Point2f>>;

/// Zhang's calibration of one camera. Views may have different point counts
/// (partial views). Throws CalibrationInputError on too few usable views or
/// mismatched inputs, and std::invalid_argument for invalid options.
CameraCalibrationResult calibrate_camera(const ObjectViews& object, const ImageViews& image, cv::Size image_size,
                                         const CameraCalibrationOptions& options);

/// Stereo extrinsics from pairs of views with the same points in both images
/// (object[i] seen as left[i] and right[i]), starting from the mono results.
StereoCalibrationResult calibrate_stereo(const ObjectViews& object, const ImageViews& left, const ImageViews& right,
                                         const CameraCalibrationResult& left_camera,
                                         const CameraCalibrationResult& right_camera,
                                         const CameraCalibrationOptions& options);

/// RMS reprojection error of points seen by a calibrated camera in one view.
double reprojection_rms(const std::vector<cv::Point3f>& object, const std::vector<cv::Point2f>& image,
                        const cv::Matx33d& K, const std::vector<double>& D, const cv::Vec3d& rvec,
                        const cv::Vec3d& tvec);

}  // namespace mspipe::calibration
