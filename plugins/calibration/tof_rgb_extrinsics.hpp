// ToF-to-RGB extrinsics (thesis section 2.9.1): the ToF (amplitude / IR image)
// and each colour camera see the same checkerboard; two stereo calibrations
// with fixed intrinsics (cv::stereoCalibrate, CALIB_FIX_INTRINSIC) give the
// ToF's pose in the left camera and in the right camera.
//
// Convention: T_colour_tof maps ToF coordinates to the colour camera (as
// cv::stereoCalibrate's R, T with the ToF as the first camera), in the unit of
// the square size (metres for sensors.tof_stereo_fusion). pose_numbers() gives
// the same transform as that stage's `tof_to_left` expects: x y z roll pitch
// yaw (unit, deg) with R = Rz(yaw) Ry(pitch) Rx(roll); matrix_numbers() the 16
// row-major numbers.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "aruco_board.hpp"

namespace mspipe::calibration {

struct CheckerboardSpec {
  cv::Size inner_corners{9, 6};  ///< columns x rows of inner corners
  double square_size = 0.002;    ///< the thesis's board: 2 mm squares (metres)
};

struct PairExtrinsics {
  Eigen::Isometry3d T_colour_tof = Eigen::Isometry3d::Identity();
  double rms_px = 0.0;  ///< cv::stereoCalibrate's RMS reprojection error
  int views_used = 0;
  std::vector<std::string> skipped;  ///< names of views where a board was not found in either image
};

/// One stereo calibration ToF -> colour from paired views (same index, same
/// moment). Views where the board is not found in both images are skipped (and
/// named); fewer than 3 usable views, mismatched counts or an invalid camera
/// throw std::invalid_argument.
PairExtrinsics calibrate_tof_colour_pair(const std::vector<cv::Mat>& tof_images,
                                         const std::vector<cv::Mat>& colour_images, const CameraIntrinsics& tof,
                                         const CameraIntrinsics& colour, const CheckerboardSpec& board,
                                         const std::vector<std::string>& names = {});

struct TofRgbExtrinsics {
  PairExtrinsics left, right;
};

/// Both stereo calibrations (the thesis's "twice").
TofRgbExtrinsics calibrate_tof_rgb(const std::vector<cv::Mat>& tof_images, const std::vector<cv::Mat>& left_images,
                                   const std::vector<cv::Mat>& right_images, const CameraIntrinsics& tof,
                                   const CameraIntrinsics& left, const CameraIntrinsics& right,
                                   const CheckerboardSpec& board, const std::vector<std::string>& names = {});

/// x y z roll pitch yaw (deg), the inverse of sensors' transform_from_numbers for 6 numbers.
std::vector<double> pose_numbers(const Eigen::Isometry3d& T);
/// The 4x4 matrix, row-major.
std::vector<double> matrix_numbers(const Eigen::Isometry3d& T);

}  // namespace mspipe::calibration
