// Board frame (eq. 3.5-3.7) and the point-based hand-eye with its Umeyama refinement.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "board_frame.hpp"
#include "point_handeye.hpp"

namespace mspipe::calibration {
namespace {

Eigen::Isometry3d make_pose(double rx, double ry, double rz, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = t;
  return T;
}

// n dots on a circle of `radius` in the board's plane, counter-clockwise from +x, and a point above.
ReferencePoints board_points(const Eigen::Isometry3d& T, int n, double radius, double above = 50.0) {
  ReferencePoints p;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    p.on_board.push_back(T * Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), 0.0));
  }
  p.above = T * Eigen::Vector3d(0, 0, above);
  return p;
}

double rotation_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
}

TEST(FramesBoardFrame, MatchesAKnownPose) {
  const Eigen::Isometry3d T = make_pose(0.3, -0.2, 1.1, {10, -20, 300});
  const BoardFrame f = board_frame(board_points(T, 8, 50));
  EXPECT_LT((f.T_points_board.matrix() - T.matrix()).norm(), 1e-9);
  EXPECT_LT(f.plane_rms, 1e-9);
  EXPECT_NEAR(f.above_height, 50.0, 1e-9);
  EXPECT_EQ(f.plane_residuals.size(), 8u);
}

TEST(FramesBoardFrame, NormalSignFollowsThePointAbove) {
  const Eigen::Isometry3d T = make_pose(0.1, 0.2, 0.3, {0, 0, 200});
  ReferencePoints p = board_points(T, 6, 40);
  p.above = T * Eigen::Vector3d(3, -2, -30);  // below: the frame flips
  const BoardFrame f = board_frame(p);
  EXPECT_NEAR(f.normal.dot(T.linear().col(2)), -1.0, 1e-9);
  // x still points to the first point, and the frame is right-handed.
  EXPECT_NEAR(f.T_points_board.linear().col(0).dot(T.linear().col(0)), 1.0, 1e-9);
  EXPECT_NEAR(f.T_points_board.linear().determinant(), 1.0, 1e-9);
}

TEST(FramesBoardFrame, WithoutAPointAboveTheOrderingFixesTheSign) {
  const Eigen::Isometry3d T = make_pose(-0.4, 0.5, 2.0, {5, 5, 5});
  ReferencePoints p = board_points(T, 5, 30);
  p.above.reset();
  EXPECT_NEAR(board_frame(p).normal.dot(T.linear().col(2)), 1.0, 1e-9);
  std::reverse(p.on_board.begin() + 1, p.on_board.end());  // clockwise, same first point
  EXPECT_NEAR(board_frame(p).normal.dot(T.linear().col(2)), -1.0, 1e-9);
}

TEST(FramesBoardFrame, BadInputsAreClearErrors) {
  ReferencePoints p;
  p.on_board = {{0, 0, 0}, {1, 0, 0}};
  p.above = Eigen::Vector3d(0, 0, 1);
  EXPECT_THROW(board_frame(p), FrameError);
  p.on_board = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  try {
    board_frame(p);
    FAIL() << "collinear points accepted";
  } catch (const FrameError& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
  p.on_board = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}};
  p.above = Eigen::Vector3d(5, 5, 0);  // in the plane
  EXPECT_THROW(board_frame(p), FrameError);
  p.above = Eigen::Vector3d(0, 0, std::nan(""));
  EXPECT_THROW(board_frame(p), FrameError);
  p.on_board = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
  EXPECT_THROW(board_frame(p), FrameError);
}

TEST(FramesPointHandEye, RecoversAKnownTransformExactly) {
  const Eigen::Isometry3d T_base_world = make_pose(0.2, -0.1, 0.7, {300, -120, -80});
  const Eigen::Isometry3d T_camera_world = make_pose(M_PI - 0.3, 0.1, -0.4, {15, -10, 250});
  const Eigen::Isometry3d T_base_hand = make_pose(0.5, 0.4, -0.2, {200, 50, 100});
  const PointHandEye r =
      point_handeye(board_points(T_base_world, 8, 50), board_points(T_camera_world, 8, 50), T_base_hand);
  const Eigen::Isometry3d truth = T_base_world * T_camera_world.inverse();
  EXPECT_LT((r.T_base_camera.matrix() - truth.matrix()).norm(), 1e-9);
  ASSERT_TRUE(r.T_hand_camera.has_value());
  EXPECT_LT((r.T_hand_camera->matrix() - (T_base_hand.inverse() * truth).matrix()).norm(), 1e-9);
  EXPECT_EQ(r.residuals.size(), 8u);
  EXPECT_LT(r.max, 1e-9);
  const PointHandEye u = point_handeye_umeyama(board_points(T_base_world, 8, 50), board_points(T_camera_world, 8, 50));
  EXPECT_LT((u.T_base_camera.matrix() - truth.matrix()).norm(), 1e-9);
  EXPECT_LT((u.T_base_world.matrix() - T_base_world.matrix()).norm(), 1e-9);
}

TEST(FramesPointHandEye, WithinTheNoiseAndUmeyamaIsNotWorse) {
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.25);  // mm per coordinate, as the field notes' simulation
  const Eigen::Isometry3d T_base_world = make_pose(0.1, 0.05, 0.9, {250, 100, -60});
  const Eigen::Isometry3d T_camera_world = make_pose(M_PI, 0.2, 0.3, {0, 20, 220});
  const Eigen::Isometry3d truth = T_base_world * T_camera_world.inverse();
  // Error at the board's working area: the mean distance of transformed test points from the truth.
  auto error = [&](const Eigen::Isometry3d& T) {
    double sum = 0;
    int count = 0;
    for (double x = -40; x <= 40; x += 20)
      for (double y = -40; y <= 40; y += 20) {
        const Eigen::Vector3d pc = T_camera_world * Eigen::Vector3d(x, y, 0);
        sum += (T * pc - truth * pc).norm();
        ++count;
      }
    return sum / count;
  };
  double plane_sum = 0, umeyama_sum = 0;
  const int trials = 200;
  for (int trial = 0; trial < trials; ++trial) {
    const int n = 4 + trial % 6;  // 4-9 points
    ReferencePoints touched = board_points(T_base_world, n, 50), seen = board_points(T_camera_world, n, 50);
    for (auto& p : touched.on_board) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    for (auto& p : seen.on_board) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    const PointHandEye a = point_handeye(touched, seen);
    const PointHandEye b = point_handeye_umeyama(touched, seen);
    plane_sum += error(a.T_base_camera);
    umeyama_sum += error(b.T_base_camera);
    EXPECT_LT(rotation_deg(a.T_base_camera, truth), 2.0);
    EXPECT_LE(b.rms, a.rms + 1e-12);  // the least-squares fit minimises exactly this
  }
  const double plane_mean = plane_sum / trials, umeyama_mean = umeyama_sum / trials;
  EXPECT_LT(plane_mean, 1.0);  // mm, with 0.25 mm per-coordinate noise on both sets
  EXPECT_LE(umeyama_mean, plane_mean);
  std::printf("mean board-area error: plane frames %.3f mm, Umeyama %.3f mm\n", plane_mean, umeyama_mean);
}

TEST(FramesPointHandEye, BadInputsAreClearErrors) {
  const Eigen::Isometry3d T = make_pose(0, 0, 0, {0, 0, 100});
  ReferencePoints a = board_points(T, 6, 50), b = board_points(T, 5, 50);
  EXPECT_THROW(point_handeye(a, b), FrameError);
  EXPECT_THROW(point_handeye_umeyama(a, b), FrameError);
  ReferencePoints line;
  for (int i = 0; i < 6; ++i) line.on_board.push_back({i * 10.0, 0, 0});
  line.above = Eigen::Vector3d(0, 0, 10);
  EXPECT_THROW(point_handeye(a, line), FrameError);
  EXPECT_THROW(point_handeye_umeyama(line, a), FrameError);
  EXPECT_THROW(fit_rigid({{0, 0, 0}, {1, 0, 0}}, {{0, 0, 0}, {1, 0, 0}}), FrameError);
}

}  // namespace
}  // namespace mspipe::calibration
