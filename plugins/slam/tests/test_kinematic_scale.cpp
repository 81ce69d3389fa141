#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "tracking/kinematic_scale.hpp"

namespace mspipe::slam {
namespace {

Eigen::Isometry3d pose(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

TEST(KinematicScale, EquationSixThreeIsTheRatioOfTranslations) {
  // Robot: the camera moved 6 mm (and rotated); SLAM measured the same motion with |t| = 2.
  const Eigen::Isometry3d P_i = pose(0.3, {0, 0, 1}, {0.1, 0.2, 0.3});
  const Eigen::Isometry3d P_f_rel = pose(0.05, {1, 0, 0}, {0.006, 0.0, 0.0});
  const Eigen::Isometry3d P_f = P_i * P_f_rel;
  Eigen::Isometry3d T_21 = P_f_rel.inverse();
  T_21.translation() *= 2.0 / 0.006;  // the SLAM's unit map
  EXPECT_NEAR(kinematic_scale(P_i, P_f, T_21), 0.003, 1e-12);
  EXPECT_NEAR(kinematic_scale_relative_std(P_i, P_f, 0.001), std::sqrt(2.0) / 6.0, 1e-9);
  EXPECT_EQ(kinematic_scale(P_i, P_f, Eigen::Isometry3d::Identity()), 0.0);
}

TEST(KinematicScale, AlignmentRecoversAKnownSimilarity) {
  Sim3 truth;
  truth.s = 0.0137;
  truth.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  truth.t = Eigen::Vector3d(0.02, -0.05, 0.16);
  std::vector<Eigen::Isometry3d> slam, robot;
  for (int i = 0; i < 40; ++i) {
    const Eigen::Isometry3d s = pose(0.02 * i, {0, 1, 0.3}, {std::sin(0.3 * i), 0.1 * i, std::cos(0.2 * i)});
    Eigen::Isometry3d r = Eigen::Isometry3d::Identity();
    r.linear() = truth.R * s.linear();
    r.translation() = truth * s.translation();
    slam.push_back(s);
    robot.push_back(r);
  }
  const auto a = align_to_robot(slam, robot, true, 0.001);
  ASSERT_TRUE(a);
  EXPECT_NEAR(a->S.s, truth.s, 1e-12);
  EXPECT_TRUE(a->S.R.isApprox(truth.R, 1e-12));
  EXPECT_TRUE(a->S.t.isApprox(truth.t, 1e-12));
  const auto rigid = align_to_robot(slam, robot, false, 0.001);
  ASSERT_TRUE(rigid);
  EXPECT_EQ(rigid->S.s, 1.0);
  EXPECT_TRUE(rigid->S.R.isApprox(truth.R, 1e-12));
  EXPECT_FALSE(align_to_robot({slam[0], slam[1]}, {robot[0], robot[1]}, true, 0.001));
}

// With noisy robot positions (nearly collinear camera path, as an endoscope's
// insertion), the scale error stays within the predicted standard deviation
// and the rotation, taken from the orientations, stays right.
TEST(KinematicScale, NoisyAlignmentMatchesItsPredictedUncertainty) {
  const double sigma = 0.001;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, sigma), rot_noise(0.0, 0.2 * M_PI / 180);
  std::vector<double> errors;
  double predicted = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Eigen::Isometry3d> slam, robot;
    for (int i = 0; i < 300; ++i) {
      const double t = i / 30.0;
      // 10 mm insertion oscillation plus a small 2 mm sideways sway (robot frame, metres).
      const Eigen::Vector3d c(0.002 * std::sin(0.9 * t), 0.0005 * std::cos(0.4 * t), 0.01 * std::sin(0.6 * t));
      Eigen::Isometry3d r = pose(0.05 * std::sin(t), {0, 1, 0}, c);
      Eigen::Isometry3d s = r;
      s.translation() = c / 0.02;  // SLAM units: 1 = 2 cm
      const Eigen::Vector3d dr(rot_noise(rng), rot_noise(rng), rot_noise(rng));
      r.linear() = r.linear() * Eigen::AngleAxisd(dr.norm(), dr.normalized()).toRotationMatrix();
      r.translation() += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      slam.push_back(s);
      robot.push_back(r);
    }
    const auto a = align_to_robot(slam, robot, true, sigma);
    ASSERT_TRUE(a);
    errors.push_back(a->S.s / 0.02 - 1.0);
    predicted = a->scale_relative_std;
    EXPECT_LT(Eigen::AngleAxisd(a->S.R).angle(), 0.1 * M_PI / 180);  // 0.2 deg per pose, averaged
  }
  double sum2 = 0.0;
  for (double e : errors) sum2 += e * e;
  const double measured = std::sqrt(sum2 / static_cast<double>(errors.size()));
  EXPECT_GT(measured, 0.6 * predicted);
  EXPECT_LT(measured, 1.4 * predicted);
  EXPECT_LT(predicted, 0.02);
}

}  // namespace
}  // namespace mspipe::slam
