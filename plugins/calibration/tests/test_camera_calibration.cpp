// Camera calibration with known answers: synthetic views of a known board from a
// known camera, rendered chessboards, bad inputs, and OpenCV's stereo sample.
#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calibration_files.hpp"
#include "camera_calibration.hpp"
#include "chessboard_detection.hpp"

namespace mspipe::calibration {
namespace {

namespace fs = std::filesystem;

const cv::Matx33d kK(800, 0, 322, 0, 805, 241, 0, 0, 1);
const std::vector<double> kD = {-0.12, 0.05, 0.001, -0.0005, 0};

// Board poses: tilted about varied axes, 0.5-0.8 m away (board units: mm).
std::vector<std::pair<cv::Vec3d, cv::Vec3d>> board_poses() {
  std::vector<std::pair<cv::Vec3d, cv::Vec3d>> poses;
  for (int i = 0; i < 12; ++i) {
    const double a = 0.35 * std::sin(1.3 * i), b = 0.35 * std::cos(0.7 * i + 0.4), c = 0.2 * std::sin(0.5 * i);
    poses.push_back({cv::Vec3d(a, b, c), cv::Vec3d(-120 + 10 * (i % 4), -80 + 8 * (i % 3), 500 + 25 * i)});
  }
  return poses;
}

void synthetic_views(const cv::Matx33d& K, const std::vector<double>& D, const cv::Vec3d& rig_r, const cv::Vec3d& rig_t,
                     double noise_px, ObjectViews& object, ImageViews& image, unsigned seed) {
  const auto model = chessboard_model_points(cv::Size(9, 6), 30.0);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise_px);
  for (const auto& [r, t] : board_poses()) {
    // Compose the board pose with the rig transform (left camera -> this camera).
    cv::Vec3d rr, tt;
    cv::composeRT(r, t, rig_r, rig_t, rr, tt);
    std::vector<cv::Point2f> pts;
    cv::projectPoints(model, rr, tt, K, D, pts);
    for (auto& p : pts) p += cv::Point2f(static_cast<float>(n(rng)), static_cast<float>(n(rng)));
    object.push_back(model);
    image.push_back(pts);
  }
}

TEST(CameraCalibration, RecoversAKnownCameraFromSyntheticViews) {
  ObjectViews object;
  ImageViews image;
  synthetic_views(kK, kD, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), 0.1, object, image, 1);
  const auto r = calibrate_camera(object, image, cv::Size(640, 480), {});
  EXPECT_LT(r.rms_px, 0.2);
  EXPECT_NEAR(r.K(0, 0), 800, 800 * 0.003);
  EXPECT_NEAR(r.K(1, 1), 805, 805 * 0.003);
  EXPECT_NEAR(r.K(0, 2), 322, 1.5);
  EXPECT_NEAR(r.K(1, 2), 241, 1.5);
  EXPECT_NEAR(r.D[0], -0.12, 0.02);
  ASSERT_EQ(r.per_view_rms_px.size(), 12u);
  for (double e : r.per_view_rms_px) EXPECT_LT(e, 0.25);
}

TEST(CameraCalibration, RecoversAKnownStereoRig) {
  const cv::Vec3d rig_r(0.0, 0.03, 0.01), rig_t(-60, 0.5, 1.0);  // left -> right
  const cv::Matx33d K2(790, 0, 318, 0, 792, 236, 0, 0, 1);
  ObjectViews ol, orr;
  ImageViews il, ir;
  synthetic_views(kK, kD, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), 0.05, ol, il, 2);
  synthetic_views(K2, kD, rig_r, rig_t, 0.05, orr, ir, 3);
  const auto left = calibrate_camera(ol, il, cv::Size(640, 480), {});
  const auto right = calibrate_camera(orr, ir, cv::Size(640, 480), {});
  const auto s = calibrate_stereo(ol, il, ir, left, right, {});
  EXPECT_LT(s.rms_px, 0.15);
  EXPECT_NEAR(s.T[0], -60, 0.5);
  EXPECT_NEAR(s.T[1], 0.5, 0.5);
  cv::Vec3d rv;
  cv::Rodrigues(s.R, rv);
  EXPECT_LT(cv::norm(rv - rig_r), 2e-3);
  const auto c = s.to_calibration();
  ASSERT_EQ(c.cameras.size(), 2u);
  // cam0_cam1 maps right to left: its translation is -R^T T.
  EXPECT_NEAR(c.transforms.at("cam0_cam1").translation().x(), 60, 0.6);
}

TEST(CameraCalibration, DetectsARenderedChessboard) {
  // A 10x7-square board (9x6 inner corners), 40 px squares, warped by a mild homography.
  cv::Mat board(7 * 40 + 80, 10 * 40 + 80, CV_8UC1, cv::Scalar(255));
  for (int r = 0; r < 7; ++r) {
    for (int c = 0; c < 10; ++c) {
      if ((r + c) % 2 == 0) board(cv::Rect(40 + c * 40, 40 + r * 40, 40, 40)).setTo(0);
    }
  }
  const cv::Matx33d H(1.1, 0.05, 60, -0.04, 1.0, 50, 0.0001, 0.0002, 1);
  cv::Mat image;
  cv::warpPerspective(board, image, cv::Mat(H), cv::Size(640, 480), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 255);
  std::vector<cv::Point2f> corners;
  ASSERT_TRUE(detect_chessboard(image, cv::Size(9, 6), corners));
  ASSERT_EQ(corners.size(), 54u);
  // The first detected corner is at one of the board's extreme corners; every corner is on the grid.
  std::vector<cv::Point2f> grid;
  for (int r = 1; r <= 6; ++r) {
    for (int c = 1; c <= 9; ++c)
      grid.emplace_back(static_cast<float>(39.5 + c * 40), static_cast<float>(39.5 + r * 40));
  }
  std::vector<cv::Point2f> expected;
  cv::perspectiveTransform(grid, expected, cv::Mat(H));
  for (const auto& p : corners) {
    double best = 1e9;
    for (const auto& q : expected) best = std::min(best, static_cast<double>(cv::norm(p - q)));
    EXPECT_LT(best, 0.3);
  }
  cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(128));
  EXPECT_FALSE(detect_chessboard(blank, cv::Size(9, 6), corners));
  EXPECT_TRUE(corners.empty());
}

TEST(CameraCalibration, BadInputsGiveClearErrors) {
  ObjectViews object;
  ImageViews image;
  synthetic_views(kK, kD, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), 0.1, object, image, 4);
  object.resize(2);
  image.resize(2);
  try {
    calibrate_camera(object, image, cv::Size(640, 480), {});
    FAIL() << "two views calibrated";
  } catch (const CalibrationInputError& e) {
    EXPECT_NE(std::string(e.what()).find("only 2 usable views (min_views = 3)"), std::string::npos) << e.what();
  }
  image[1].pop_back();
  EXPECT_THROW(calibrate_camera(object, image, cv::Size(640, 480), {}), CalibrationInputError);
  CameraCalibrationOptions bad;
  bad.min_views = 1;
  ASSERT_NE(bad.validate(), "");
  EXPECT_EQ(bad.validate(), "min_views = 1 is below the minimum 2");
  EXPECT_THROW(calibrate_camera(object, image, cv::Size(640, 480), bad), std::invalid_argument);
}

TEST(CameraCalibration, OpenCvStereoSampleMatchesItsReference) {
  const fs::path dir = fs::path(MSPIPE_SHARED_DATA) / "calib/opencv_stereo_chessboard";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " is missing";
  ObjectViews object;
  ImageViews left, right;
  const auto model = chessboard_model_points(cv::Size(9, 6), 25.0);
  const auto lf = list_files(dir / "left*.jpg"), rf = list_files(dir / "right*.jpg");
  ASSERT_EQ(lf.size(), rf.size());
  for (std::size_t i = 0; i < lf.size(); ++i) {
    std::vector<cv::Point2f> a, b;
    if (!detect_chessboard(cv::imread(lf[i].string(), cv::IMREAD_GRAYSCALE), cv::Size(9, 6), a)) continue;
    if (!detect_chessboard(cv::imread(rf[i].string(), cv::IMREAD_GRAYSCALE), cv::Size(9, 6), b)) continue;
    object.push_back(model);
    left.push_back(a);
    right.push_back(b);
  }
  ASSERT_GE(object.size(), 10u);
  const auto l = calibrate_camera(object, left, cv::Size(640, 480), {});
  const auto r = calibrate_camera(object, right, cv::Size(640, 480), {});
  const auto s = calibrate_stereo(object, left, right, l, r, {});
  EXPECT_LE(l.rms_px, 0.41);
  EXPECT_LE(s.rms_px, 0.45);
  cv::FileStorage ref((dir / "left_intrinsics.yml").string(), cv::FileStorage::READ);
  cv::Mat K;
  ref["camera_matrix"] >> K;
  for (const auto& [row, col] : {std::pair{0, 0}, {1, 1}, {0, 2}, {1, 2}}) {
    EXPECT_NEAR(l.K(row, col), K.at<double>(row, col), 0.01 * K.at<double>(row, col)) << row << "," << col;
  }
}

}  // namespace
}  // namespace mspipe::calibration
