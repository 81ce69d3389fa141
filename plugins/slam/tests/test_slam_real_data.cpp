// The SLAM on real data from ../shared/data (skipped when it is missing).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "euroc_dataset.hpp"
#include "rectifier.hpp"
#include "slam_test_support.hpp"

namespace mspipe::slam {
namespace {

namespace fs = std::filesystem;

const fs::path kData = MSPIPE_SHARED_DATA;

// slambook's rgbd_5frames: 5 real RGB-D frames (depth scale 1000) with their
// camera-to-world poses; the camera moves about 0.3 m and 10-20 degrees per frame.
TEST(SlamRealData, RgbdFiveFramesAreAllTracked) {
  const fs::path root = kData / "slambook/rgbd_5frames";
  if (!fs::exists(root / "pose.txt")) GTEST_SKIP() << root << " is missing";
  ASSERT_NE(testing::committed_vocabulary(), nullptr);
  std::vector<Eigen::Isometry3d> truth;
  std::ifstream poses(root / "pose.txt");
  for (std::string line; std::getline(poses, line);) {
    std::istringstream ss(line);
    double tx, ty, tz, qx, qy, qz, qw;
    if (!(ss >> tx >> ty >> tz >> qx >> qy >> qz >> qw)) continue;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(tx, ty, tz);
    truth.push_back(T);
  }
  ASSERT_EQ(truth.size(), 5u);

  SlamOptions o;
  o.relocalization = o.loop_closing = false;  // tracking and mapping alone
  o.mode = SensorMode::kRgbd;
  o.mapping_thread = false;
  SlamSystem slam(o, testing::committed_vocabulary());
  for (int i = 1; i <= 5; ++i) {
    Frame f;
    f.index = static_cast<std::uint64_t>(i - 1);
    f.timestamp = (i - 1) / 30.0;
    f.image = cv::imread((root / "color" / (std::to_string(i) + ".png")).string(), cv::IMREAD_COLOR);
    const cv::Mat raw = cv::imread((root / "depth" / (std::to_string(i) + ".pgm")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(f.image.empty());
    ASSERT_EQ(raw.type(), CV_16UC1);
    raw.convertTo(f.depth, CV_32FC1, 1.0 / 1000.0);
    f.camera.width = f.image.cols;
    f.camera.height = f.image.rows;
    f.camera.fx = 518.0;
    f.camera.fy = 519.0;
    f.camera.cx = 325.5;
    f.camera.cy = 253.5;
    const FrameResult r = slam.process(f);
    EXPECT_TRUE(r.valid) << "frame " << i << " (" << r.matches << " matches, " << r.inliers << " inliers)";
  }
  slam.finish();
  std::vector<std::optional<Eigen::Isometry3d>> estimate;
  for (const auto& [t, p] : slam.frame_poses()) estimate.push_back(p);
  const auto se3 = testing::trajectory_error(estimate, truth, false);
  EXPECT_EQ(se3.pairs, 5u);
  // The estimate that never moves, aligned (se3): every frame at the ground truth's mean position.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& T : truth) mean += T.translation() / static_cast<double>(truth.size());
  double zero_motion_sq = 0.0;
  for (const auto& T : truth) zero_motion_sq += (T.translation() - mean).squaredNorm();
  const double zero_motion_ate = std::sqrt(zero_motion_sq / static_cast<double>(truth.size()));
  std::printf("rgbd_5frames: ATE (se3) %.4f m over %.3f m travelled; the estimate that never moves: %.4f m\n",
              se3.ate_rmse, testing::distance_travelled(truth), zero_motion_ate);
  EXPECT_LT(se3.ate_rmse, 0.05);
  // Issue 23: well below the estimate that never moves (measured 2026-12-24: 28.3 mm against 809 mm).
  EXPECT_LT(se3.ate_rmse, 0.2 * zero_motion_ate);
}

// EuRoC V1_01, the first 40 stereo frames: the vehicle stands on the ground. A frozen estimate
// passes this test (see the end): it checks tracking and a bound, not that the SLAM beats zero motion.
TEST(SlamRealData, EurocStandingStillStereoHasNoDrift) {
  const fs::path root = kData / "euroc_v101_micro";
  if (!fs::exists(root / "mav0")) GTEST_SKIP() << root << " is missing";
  ASSERT_NE(testing::committed_vocabulary(), nullptr);
  sensors::EurocSequence sequence(root, {"cam0", "cam1"});
  const std::optional<Trajectory> gt = sequence.groundtruth();
  ASSERT_TRUE(gt);
  SlamOptions o;
  o.relocalization = o.loop_closing = false;  // tracking and mapping alone
  o.mode = SensorMode::kStereo;
  o.mapping_thread = false;
  SlamSystem slam(o, testing::committed_vocabulary());
  std::optional<sensors::Rectifier> rectifier;
  std::vector<double> stamps;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    std::optional<Frame> raw = sequence.read(i);
    ASSERT_TRUE(raw);
    if (!rectifier) rectifier.emplace(raw->camera, raw->camera_right, raw->T_left_right);
    const Frame f = rectifier->apply(*raw);
    const FrameResult r = slam.process(f);
    EXPECT_TRUE(r.valid) << "frame " << i;
    stamps.push_back(f.timestamp);
  }
  slam.finish();
  const auto poses = slam.frame_poses();
  ASSERT_TRUE(poses.front().T_world_camera && poses.back().T_world_camera);
  const Eigen::Isometry3d est_rel = poses.front().T_world_camera->inverse() * *poses.back().T_world_camera;
  // Ground truth of the same two instants (nearest stamps), in the rectified camera frame.
  auto nearest = [&](double t) {
    const StampedPose* best = &gt->poses.front();
    for (const StampedPose& p : gt->poses)
      if (std::fabs(p.timestamp - t) < std::fabs(best->timestamp - t)) best = &p;
    return best->T_world_camera;
  };
  const Eigen::Matrix3d R = rectifier->R_left_rect_raw();
  const Eigen::Isometry3d gt_rel_raw = nearest(stamps.front()).inverse() * nearest(stamps.back());
  const Eigen::Vector3d gt_rel = R * gt_rel_raw.translation();
  const double drift = (est_rel.translation() - gt_rel).norm();
  // The estimate that never moves (identity relative pose): its drift is the ground truth's own motion.
  const double zero_motion_drift = gt_rel.norm();
  std::printf(
      "euroc_v101_micro: %zu frames, estimated motion %.2f mm, ground truth %.2f mm, drift %.2f mm "
      "(the estimate that never moves: %.2f mm)\n",
      poses.size(), est_rel.translation().norm() * 1000, gt_rel.norm() * 1000, drift * 1000, zero_motion_drift * 1000);
  // Not asserted: drift < zero_motion_drift. Measured 2026-12-24 it is 1.64 mm against 1.42 mm, so a
  // frozen estimate passes this test too (issue 23). The cause is the ground truth, not the SLAM:
  // over these 40 frames it turns 0.171 deg and moves 1.42 mm, while the images turn 0.009 deg and
  // scale by 3.5e-5, under 0.1 mm forward at the map's median depth of 2.2 m
  // (tools/euroc_standstill_check.py, independent of mspipe); the SLAM turns 0.011 deg, as the
  // images do. With the ground truth's error larger than the motion, no estimate can be shown to
  // beat zero motion on this sequence: that needs a recording that moves. Checked: tracking
  // throughout (above) and a drift within 3 mm, the ground truth's error here (1.42 mm) plus the
  // SLAM's own jitter on this sequence (up to 1.7 mm at frame 16; `euroc_stereo.yaml`'s trajectory).
  EXPECT_LT(drift, 0.003);
}

}  // namespace
}  // namespace mspipe::slam
