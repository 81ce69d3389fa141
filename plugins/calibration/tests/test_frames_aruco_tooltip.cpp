// ArUco on OpenCV's real photos; the thesis board's points; the ToF tool tip on a
// synthetic plane sequence; ToF-to-RGB extrinsics on rendered checkerboards.
#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aruco_board.hpp"
#include "tof_rgb_extrinsics.hpp"
#include "tooltip_calibration.hpp"

namespace mspipe::calibration {
namespace {

const std::filesystem::path kAruco = std::filesystem::path(MSPIPE_SHARED_DATA) / "calib" / "aruco";

// gboriginal.png is coded with OpenCV's custom tutorial dictionary (tutorial_dict.yml, not shipped): no
// predefined dictionary decodes it, so the real-photo test uses the single-marker photo (DICT_6X6_250).
TEST(FramesAruco, SingleMarkersPhotoGivesMarkersAndPlausiblePoses) {
  if (!std::filesystem::exists(kAruco / "singlemarkersoriginal.jpg")) GTEST_SKIP() << kAruco << " is missing";
  const cv::Mat image = cv::imread((kAruco / "singlemarkersoriginal.jpg").string());
  const auto markers = detect_markers(image);
  EXPECT_EQ(markers.size(), 6u);
  const CameraIntrinsics camera = read_camera_intrinsics(kAruco / "tutorial_camera_params.yml");
  const auto poses = estimate_marker_poses(markers, 0.05, camera);
  ASSERT_EQ(poses.size(), markers.size());
  for (const auto& p : poses) {
    const double z = p.T_camera_marker.translation().z();
    EXPECT_GT(z, 0.1) << "marker " << p.id;  // metres: at desk distance in front of the camera
    EXPECT_LT(z, 2.0) << "marker " << p.id;
    EXPECT_LT(p.T_camera_marker.linear().col(2).z(), -0.3) << "marker " << p.id;  // facing the camera
    EXPECT_LT(p.reprojection_px, 2.0) << "marker " << p.id;
  }
  // The thesis board around the first marker: 8 dots at 50 mm, a plane frame equal to the marker's pose.
  ThesisBoard board;
  board.radius = 0.05;
  board.above_height = 0.05;
  const BoardFrame f = board_frame(thesis_board_points(poses[0].T_camera_marker, board));
  EXPECT_LT((f.T_points_board.matrix() - poses[0].T_camera_marker.matrix()).norm(), 1e-9);
}

TEST(FramesAruco, ThesisBoardPointsAndBadInputs) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(10, 20, 300);
  const ReferencePoints p = thesis_board_points(T, ThesisBoard{});
  ASSERT_EQ(p.on_board.size(), 8u);
  EXPECT_LT((p.on_board[0] - Eigen::Vector3d(60, 20, 300)).norm(), 1e-9);
  EXPECT_LT((*p.above - Eigen::Vector3d(10, 20, 250)).norm(), 1e-9);  // towards the camera
  // The frame built from them is the marker's pose.
  EXPECT_LT((board_frame(p).T_points_board.matrix() - T.matrix()).norm(), 1e-9);
  ThesisBoard bad;
  bad.dots = 2;
  EXPECT_THROW(thesis_board_points(T, bad), FrameError);
  EXPECT_THROW(aruco_dictionary_id("DICT_9X9"), std::invalid_argument);
  EXPECT_THROW(detect_markers(cv::Mat()), std::invalid_argument);
}

// A ToF frame of a plane at `distance` along a tilted axis, with noise and outliers.
std::vector<Eigen::Vector3d> plane_points(double distance, double rho, double theta, std::mt19937& rng) {
  const Eigen::Vector3d n(std::tan(theta), std::tan(rho), 1.0);
  const Eigen::Vector3d normal = n.normalized();
  std::normal_distribution<double> noise(0.0, 0.5);
  std::uniform_real_distribution<double> outlier(0.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int v = 0; v < 60; ++v)
    for (int u = 0; u < 80; ++u) {
      const Eigen::Vector3d ray((u - 40) / 100.0, (v - 30) / 100.0, 1.0);
      const double t = distance / normal.dot(ray);  // ray hits n . p = distance
      Eigen::Vector3d p = ray * (t + noise(rng));
      if (outlier(rng) < 0.05) p *= 0.7;  // flying pixels
      points.push_back(p);
    }
  return points;
}

TEST(FramesTooltip, RecoversTheKnownOffsetAndOrientation) {
  std::mt19937 rng(3);
  const double offset = 25.0, rho = -0.15, theta = -0.016;
  std::vector<PlaneView> views;
  for (double d : {40.0, 60.0, 80.0, 100.0, 120.0}) {
    // The plane is `d` from the tip along the axis; the ToF is `offset` behind the tip.
    views.push_back({d, plane_points(d + offset, rho, theta, rng)});
  }
  const TooltipCalibration r = calibrate_tooltip(views);
  EXPECT_NEAR(r.offset, offset, 0.2);
  EXPECT_NEAR(r.slope, 1.0, 0.01);
  EXPECT_NEAR(r.intercept, offset, 1.0);
  EXPECT_NEAR(r.rho, rho, 0.01);
  EXPECT_NEAR(r.theta, theta, 0.01);
  EXPECT_NEAR(r.T_tof_tip.translation().norm(), offset, 0.2);
  for (const auto& v : r.views) EXPECT_NEAR(v.plane.rms, 0.5, 0.15);
  // Bad inputs.
  EXPECT_THROW(calibrate_tooltip({views[0]}), std::invalid_argument);
  EXPECT_THROW(calibrate_tooltip({views[0], views[0]}), std::invalid_argument);  // the same distance twice
  EXPECT_THROW(fit_plane_ransac({{0, 0, 0}, {1, 0, 0}}), std::invalid_argument);
}

// Renders a checkerboard (inner corners cols x rows, square s) seen by camera K at T_cam_board.
cv::Mat render_board(const cv::Mat& K, const Eigen::Isometry3d& T_cam_board, cv::Size size, cv::Size inner, double s) {
  const int px = 40;  // texture pixels per square
  cv::Mat texture((inner.height + 3) * px, (inner.width + 3) * px, CV_8U, cv::Scalar(255));
  for (int r = 0; r < inner.height + 1; ++r)
    for (int c = 0; c < inner.width + 1; ++c)
      if ((r + c) % 2 == 0) texture(cv::Rect((c + 1) * px, (r + 1) * px, px, px)).setTo(0);
  // Texture pixel (x, y) -> board point ((x / px - 2) s, (y / px - 2) s, 0): inner corner (0, 0) at texture (2px, 2px).
  Eigen::Matrix3d S;
  S << s / px, 0, -2 * s, 0, s / px, -2 * s, 0, 0, 1;
  Eigen::Matrix3d Rt;
  Rt.col(0) = T_cam_board.linear().col(0);
  Rt.col(1) = T_cam_board.linear().col(1);
  Rt.col(2) = T_cam_board.translation();
  Eigen::Matrix3d k;
  cv::cv2eigen(K, k);
  const Eigen::Matrix3d H = k * Rt * S;
  cv::Mat h;
  cv::eigen2cv(H, h);
  cv::Mat out;
  cv::warpPerspective(texture, out, h, size, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(160));
  return out;
}

TEST(FramesTofRgb, RecoversKnownExtrinsicsFromRenderedViews) {
  CameraIntrinsics tof, colour;
  tof.K = (cv::Mat_<double>(3, 3) << 220, 0, 160, 0, 220, 120, 0, 0, 1);
  colour.K = (cv::Mat_<double>(3, 3) << 700, 0, 320, 0, 700, 240, 0, 0, 1);
  Eigen::Isometry3d T_left_tof = Eigen::Isometry3d::Identity();
  T_left_tof.linear() = Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  T_left_tof.translation() = Eigen::Vector3d(-0.004, 0.002, 0.001);
  Eigen::Isometry3d T_right_tof = T_left_tof;
  T_right_tof.translation().x() -= 0.005;
  const cv::Size inner(7, 5);
  const double s = 0.004;
  std::vector<cv::Mat> t_img, l_img, r_img;
  for (int i = 0; i < 6; ++i) {
    Eigen::Isometry3d T_tof_board = Eigen::Isometry3d::Identity();
    T_tof_board.linear() = (Eigen::AngleAxisd(0.25 * std::sin(i), Eigen::Vector3d::UnitX()) *
                            Eigen::AngleAxisd(0.25 * std::cos(1.3 * i), Eigen::Vector3d::UnitY()))
                               .toRotationMatrix();
    T_tof_board.translation() = T_tof_board.linear() * Eigen::Vector3d(-3.5 * s, -2.5 * s, 0) +
                                Eigen::Vector3d(0.002 * (i % 3 - 1), 0.001 * (i % 2), 0.09 + 0.005 * i);
    t_img.push_back(render_board(tof.K, T_tof_board, {320, 240}, inner, s));
    l_img.push_back(render_board(colour.K, T_left_tof * T_tof_board, {640, 480}, inner, s));
    r_img.push_back(render_board(colour.K, T_right_tof * T_tof_board, {640, 480}, inner, s));
  }
  CheckerboardSpec board;
  board.inner_corners = inner;
  board.square_size = s;
  const TofRgbExtrinsics r = calibrate_tof_rgb(t_img, l_img, r_img, tof, colour, colour, board);
  EXPECT_EQ(r.left.views_used, 6);
  EXPECT_LT(r.left.rms_px, 0.5);
  EXPECT_LT((r.left.T_colour_tof.translation() - T_left_tof.translation()).norm(), 5e-4);
  EXPECT_LT((r.right.T_colour_tof.translation() - T_right_tof.translation()).norm(), 5e-4);
  EXPECT_LT(Eigen::AngleAxisd(r.left.T_colour_tof.linear().transpose() * T_left_tof.linear()).angle(), 0.01);
  // pose_numbers round-trips through sensors.tof_stereo_fusion's convention (Rz(yaw) Ry(pitch) Rx(roll)).
  const auto n = pose_numbers(T_left_tof);
  const double d = M_PI / 180;
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(n[5] * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(n[4] * d, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(n[3] * d, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  EXPECT_LT((R - T_left_tof.linear()).norm(), 1e-9);
  // Too few usable views.
  std::vector<cv::Mat> blank(2, cv::Mat(240, 320, CV_8U, cv::Scalar(128)));
  EXPECT_THROW(calibrate_tof_colour_pair(blank, blank, tof, colour, board), std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::calibration
