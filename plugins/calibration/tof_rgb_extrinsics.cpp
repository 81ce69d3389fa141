#include "tof_rgb_extrinsics.hpp"

#include "chessboard_detection.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

namespace mspipe::calibration {
namespace {

// The ToF amplitude image is small: a smaller sub-pixel window than for colour cameras.
bool find_corners(const cv::Mat& image, const cv::Size& pattern, std::vector<cv::Point2f>& corners) {
  return detect_chessboard(image, pattern, corners, 5);
}

void check_camera(const CameraIntrinsics& c, const std::string& what) {
  if (c.K.rows != 3 || c.K.cols != 3 || c.K.at<double>(0, 0) <= 0)
    throw std::invalid_argument("ToF-RGB extrinsics: the " + what + " camera has no valid 3x3 camera matrix");
}

}  // namespace

PairExtrinsics calibrate_tof_colour_pair(const std::vector<cv::Mat>& tof_images,
                                         const std::vector<cv::Mat>& colour_images, const CameraIntrinsics& tof,
                                         const CameraIntrinsics& colour, const CheckerboardSpec& board,
                                         const std::vector<std::string>& names) {
  if (tof_images.size() != colour_images.size())
    throw std::invalid_argument("ToF-RGB extrinsics: " + std::to_string(tof_images.size()) + " ToF views but " +
                                std::to_string(colour_images.size()) + " colour views");
  check_camera(tof, "ToF");
  check_camera(colour, "colour");
  std::vector<cv::Point3f> object;
  for (int r = 0; r < board.inner_corners.height; ++r)
    for (int c = 0; c < board.inner_corners.width; ++c)
      object.emplace_back(static_cast<float>(c * board.square_size), static_cast<float>(r * board.square_size), 0.f);
  PairExtrinsics out;
  std::vector<std::vector<cv::Point3f>> objects;
  std::vector<std::vector<cv::Point2f>> tof_points, colour_points;
  cv::Size tof_size, colour_size;
  for (std::size_t i = 0; i < tof_images.size(); ++i) {
    std::vector<cv::Point2f> a, b;
    const std::string name = i < names.size() ? names[i] : "view " + std::to_string(i);
    if (tof_images[i].empty() || colour_images[i].empty() || !find_corners(tof_images[i], board.inner_corners, a) ||
        !find_corners(colour_images[i], board.inner_corners, b)) {
      out.skipped.push_back(name);
      continue;
    }
    tof_size = tof_images[i].size();
    colour_size = colour_images[i].size();
    objects.push_back(object);
    tof_points.push_back(a);
    colour_points.push_back(b);
  }
  out.views_used = static_cast<int>(objects.size());
  if (out.views_used < 3)
    throw std::invalid_argument("ToF-RGB extrinsics: the board was found in both images of only " +
                                std::to_string(out.views_used) + " of " + std::to_string(tof_images.size()) +
                                " views; at least 3 are needed");
  cv::Mat K1 = tof.K.clone(), D1 = tof.D.empty() ? cv::Mat::zeros(1, 5, CV_64F) : tof.D.clone();
  cv::Mat K2 = colour.K.clone(), D2 = colour.D.empty() ? cv::Mat::zeros(1, 5, CV_64F) : colour.D.clone();
  cv::Mat R, T, E, F;
  out.rms_px = cv::stereoCalibrate(objects, tof_points, colour_points, K1, D1, K2, D2, tof_size, R, T, E, F,
                                   cv::CALIB_FIX_INTRINSIC,
                                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-9));
  (void)colour_size;
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  cv::cv2eigen(R, r);
  cv::cv2eigen(T, t);
  out.T_colour_tof.linear() = r;
  out.T_colour_tof.translation() = t;
  return out;
}

TofRgbExtrinsics calibrate_tof_rgb(const std::vector<cv::Mat>& tof_images, const std::vector<cv::Mat>& left_images,
                                   const std::vector<cv::Mat>& right_images, const CameraIntrinsics& tof,
                                   const CameraIntrinsics& left, const CameraIntrinsics& right,
                                   const CheckerboardSpec& board, const std::vector<std::string>& names) {
  TofRgbExtrinsics r;
  r.left = calibrate_tof_colour_pair(tof_images, left_images, tof, left, board, names);
  r.right = calibrate_tof_colour_pair(tof_images, right_images, tof, right, board, names);
  return r;
}

std::vector<double> pose_numbers(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  // R = Rz(yaw) Ry(pitch) Rx(roll)
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  double roll, yaw;
  if (std::abs(std::cos(pitch)) > 1e-9) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {  // gimbal lock: put everything in yaw
    roll = 0.0;
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  const double d = 180.0 / M_PI;
  const Eigen::Vector3d t = T.translation();
  return {t.x(), t.y(), t.z(), roll * d, pitch * d, yaw * d};
}

std::vector<double> matrix_numbers(const Eigen::Isometry3d& T) {
  std::vector<double> n;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) n.push_back(T.matrix()(r, c));
  return n;
}

}  // namespace mspipe::calibration
