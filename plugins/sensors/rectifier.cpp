#include "rectifier.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "mspipe/error.hpp"

namespace mspipe::sensors {

namespace {

cv::Mat K_of(const CameraModel& c) { return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1); }
cv::Mat D_of(const CameraModel& c) { return c.distortion.empty() ? cv::Mat() : cv::Mat(c.distortion, true); }

CameraModel pinhole_from(const cv::Mat& P, const CameraModel& size) {
  CameraModel c;
  c.width = size.width;
  c.height = size.height;
  c.fx = P.at<double>(0, 0);
  c.fy = P.at<double>(1, 1);
  c.cx = P.at<double>(0, 2);
  c.cy = P.at<double>(1, 2);
  return c;
}

void undistort_maps(const CameraModel& c, const cv::Mat& R, const cv::Mat& P, cv::Mat& mx, cv::Mat& my) {
  const cv::Size size(c.width, c.height);
  if (c.distortion_model == CameraModel::Distortion::kEquidistant)
    cv::fisheye::initUndistortRectifyMap(K_of(c), D_of(c), R, P, size, CV_32FC1, mx, my);
  else
    cv::initUndistortRectifyMap(K_of(c), D_of(c), R, P, size, CV_32FC1, mx, my);
}

cv::Mat remap(const cv::Mat& image, const cv::Mat& mx, const cv::Mat& my, int interpolation) {
  if (image.empty()) return {};
  if (image.cols != mx.cols || image.rows != mx.rows)
    throw DataError("(frame)", "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                   " but the calibration is for " + std::to_string(mx.cols) + "x" +
                                   std::to_string(mx.rows));
  cv::Mat out;
  cv::remap(image, out, mx, my, interpolation, cv::BORDER_CONSTANT);
  return out;
}

}  // namespace

Rectifier::Rectifier(const CameraModel& camera) {
  if (!camera.valid()) throw ConfigError("undistortion needs a valid camera model");
  left_out_ = camera;
  left_out_.distortion.clear();
  left_out_.distortion_model = CameraModel::Distortion::kNone;
  undistort_maps(camera, cv::Mat::eye(3, 3, CV_64F), K_of(camera), map1x_, map1y_);
}

Rectifier::Rectifier(const CameraModel& left, const CameraModel& right, const Eigen::Isometry3d& T_left_right)
    : stereo_(true) {
  if (!left.valid() || !right.valid()) throw ConfigError("rectification needs two valid camera models");
  // OpenCV wants the right camera's pose of left points: x_r = R x_l + T.
  const Eigen::Isometry3d right_from_left = T_left_right.inverse();
  cv::Mat R(3, 3, CV_64F), T(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R.at<double>(i, j) = right_from_left.linear()(i, j);
    T.at<double>(i) = right_from_left.translation()(i);
  }
  cv::Mat R1, R2, P1, P2, Q;
  const cv::Size size(left.width, left.height);
  if (left.distortion_model == CameraModel::Distortion::kEquidistant)
    cv::fisheye::stereoRectify(K_of(left), D_of(left), K_of(right), D_of(right), size, R, T, R1, R2, P1, P2, Q,
                               cv::CALIB_ZERO_DISPARITY);
  else
    cv::stereoRectify(K_of(left), D_of(left), K_of(right), D_of(right), size, R, T, R1, R2, P1, P2, Q,
                      cv::CALIB_ZERO_DISPARITY, 0);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R1_(i, j) = R1.at<double>(i, j);
  undistort_maps(left, R1, P1, map1x_, map1y_);
  undistort_maps(right, R2, P2, map2x_, map2y_);
  left_out_ = pinhole_from(P1, left);
  right_out_ = pinhole_from(P2, right);
  // Rectified: the right camera sits on the left's x axis, baseline = -P2(0,3)/fx.
  T_left_right_out_.translation() = Eigen::Vector3d(-P2.at<double>(0, 3) / P2.at<double>(0, 0), 0, 0);
}

Frame Rectifier::apply(const Frame& in) const {
  Frame out = in;
  out.image = remap(in.image, map1x_, map1y_, cv::INTER_LINEAR);
  out.depth = remap(in.depth, map1x_, map1y_, cv::INTER_NEAREST);
  out.mask = remap(in.mask, map1x_, map1y_, cv::INTER_NEAREST);
  out.labels = remap(in.labels, map1x_, map1y_, cv::INTER_NEAREST);
  out.camera = left_out_;
  if (stereo_) {
    out.right = remap(in.right, map2x_, map2y_, cv::INTER_LINEAR);
    out.camera_right = right_out_;
    out.T_left_right = T_left_right_out_;
  }
  return out;
}

}  // namespace mspipe::sensors
