// Hand-eye with known answers: every method recovers a known X from noisy
// synthetic poses; degenerate and too few poses give clear errors.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "handeye_methods.hpp"

namespace mspipe::calibration {
namespace {

Eigen::Isometry3d pose(const Eigen::Vector3d& rotvec, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (rotvec.norm() > 0) T.linear() = Eigen::AngleAxisd(rotvec.norm(), rotvec.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

const Eigen::Isometry3d kX = pose({0.3, -1.2, 0.5}, {-30, 12, 180});       // camera -> hand (mm)
const Eigen::Isometry3d kTarget = pose({0.1, 0.2, 2.9}, {400, -100, 30});  // target -> base

struct Poses {
  std::vector<Eigen::Isometry3d> hands, cameras;
};

// Hands around the target; camera poses consistent with X, with noise (rad, mm).
Poses make_poses(int n, double rot_noise, double trans_noise, bool one_axis = false) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 1);
  Poses p;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d axis =
        one_axis ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(std::sin(1.7 * i), std::cos(2.3 * i), 0.5 + std::sin(i));
    const Eigen::Isometry3d hand = pose(axis.normalized() * (0.3 + 0.04 * i),
                                        {300 + 40 * std::sin(i), -50 + 30 * std::cos(1.3 * i), 400.0 + 10 * i});
    Eigen::Isometry3d camera = (hand * kX).inverse() * kTarget;
    camera = pose(rot_noise * Eigen::Vector3d(g(rng), g(rng), g(rng)),
                  trans_noise * Eigen::Vector3d(g(rng), g(rng), g(rng))) *
             camera;
    p.hands.push_back(hand);
    p.cameras.push_back(camera);
  }
  return p;
}

class EveryMethod : public ::testing::TestWithParam<HandEyeMethod> {};

TEST_P(EveryMethod, RecoversAKnownHandEyeWithinTheNoise) {
  const Poses exact = make_poses(12, 0, 0);
  const HandEyeResult e = solve_handeye(exact.hands, exact.cameras, GetParam());
  EXPECT_LT(rotation_difference_deg(e.T_hand_camera, kX), 1e-3);
  EXPECT_LT((e.T_hand_camera.translation() - kX.translation()).norm(), 0.02);
  EXPECT_LT(e.mean_translation, 0.05);

  // Noise: 0.001 rad and 0.3 mm on the camera poses. The linear, translation-coupled solvers (Li's
  // robot-world Kronecker solution, Andreff's) are the least accurate under noise (OpenCV's own tests
  // see ~13 mm with them): they get a looser bound.
  const bool linear = GetParam() == HandEyeMethod::kLi || GetParam() == HandEyeMethod::kAndreff;
  const double max_deg = linear ? 0.6 : 0.3, max_mm = linear ? 12.0 : 5.0;
  const Poses noisy = make_poses(12, 0.001, 0.3);
  const HandEyeResult r = solve_handeye(noisy.hands, noisy.cameras, GetParam());
  EXPECT_LT(rotation_difference_deg(r.T_hand_camera, kX), max_deg) << to_string(GetParam());
  EXPECT_LT((r.T_hand_camera.translation() - kX.translation()).norm(), max_mm) << to_string(GetParam());
  ASSERT_EQ(r.residual_translation.size(), 12u);
  EXPECT_LT(r.mean_translation, 2 * max_mm);
  EXPECT_GT(r.mean_translation, 0.0);
}

INSTANTIATE_TEST_SUITE_P(HandEye, EveryMethod, ::testing::ValuesIn(all_handeye_methods()),
                         [](const auto& test) { return std::string(to_string(test.param)); });

TEST(HandEye, NamesRoundTrip) {
  for (auto m : all_handeye_methods()) EXPECT_EQ(parse_handeye_method(to_string(m)), m);
  EXPECT_FALSE(parse_handeye_method("point"));
}

TEST(HandEye, TooFewPosesIsAClearError) {
  const Poses p = make_poses(2, 0, 0);
  try {
    solve_handeye(p.hands, p.cameras, HandEyeMethod::kTsai);
    FAIL();
  } catch (const HandEyeInputError& e) {
    EXPECT_NE(std::string(e.what()).find("only 2 poses (min_poses = 3)"), std::string::npos) << e.what();
  }
  Poses q = make_poses(5, 0, 0);
  q.cameras.pop_back();
  EXPECT_THROW(solve_handeye(q.hands, q.cameras, HandEyeMethod::kPark), HandEyeInputError);
}

TEST(HandEye, RotationsAboutOneAxisAreDegenerate) {
  const Poses p = make_poses(8, 0, 0, true);
  for (auto m : all_handeye_methods()) {
    try {
      solve_handeye(p.hands, p.cameras, m);
      FAIL() << to_string(m);
    } catch (const HandEyeInputError& e) {
      EXPECT_NE(std::string(e.what()).find("same axis"), std::string::npos) << e.what();
    }
  }
}

TEST(HandEye, NearlyIdenticalPosesAreDegenerate) {
  Poses p = make_poses(1, 0, 0);
  for (int i = 0; i < 5; ++i) {
    p.hands.push_back(p.hands[0] * pose({1e-4 * i, 0, 0}, {0.01 * i, 0, 0}));
    p.cameras.push_back(p.cameras[0]);
  }
  try {
    solve_handeye(p.hands, p.cameras, HandEyeMethod::kDaniilidis);
    FAIL();
  } catch (const HandEyeInputError& e) {
    EXPECT_NE(std::string(e.what()).find("nearly identical"), std::string::npos) << e.what();
  }
  HandEyeOptions bad;
  bad.min_poses = 2;
  EXPECT_NE(bad.validate().find("min_poses = 2"), std::string::npos);
}

// A reference written hand-to-camera (SciKit-Surgery's "handeye", T_camera_hand) must be inverted before it is
// compared with X = T_hand_camera: the residual of each reading tells which one fits, and the comparison of the
// inverted reference is exact while the one as given is not (rotation and translation both differ).
TEST(HandEye, ReferenceConventionIsTellableFromTheResiduals) {
  const Poses p = make_poses(10, 0, 0);
  const Eigen::Isometry3d shipped = kX.inverse();  // T_camera_hand
  HandEyeResult right, wrong;
  right.T_hand_camera = shipped.inverse();
  wrong.T_hand_camera = shipped;
  handeye_residuals(p.hands, p.cameras, right, true);
  handeye_residuals(p.hands, p.cameras, wrong, true);
  EXPECT_LT(right.mean_translation, 1e-6);
  EXPECT_LT(right.mean_rotation_deg, 1e-4);
  EXPECT_GT(wrong.mean_translation, 10.0);
  EXPECT_GT(wrong.mean_rotation_deg, 1.0);
  const HandEyeResult r = solve_handeye(p.hands, p.cameras, HandEyeMethod::kTsai);
  EXPECT_LT(rotation_difference_deg(shipped.inverse(), r.T_hand_camera), 1e-3);
  EXPECT_LT((shipped.inverse().translation() - r.T_hand_camera.translation()).norm(), 0.02);
  EXPECT_GT(rotation_difference_deg(shipped, r.T_hand_camera), 10.0);
  EXPECT_GT((shipped.translation() - r.T_hand_camera.translation()).norm(), 100.0);
}

}  // namespace
}  // namespace mspipe::calibration
