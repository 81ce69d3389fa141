// Global BA on a map whose tissue breathes with a known motion: with the
// points' motions it recovers the true rest positions and keyframe poses
// from perturbed ones; the same observations treated as static cannot.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "pinhole_test_camera.hpp"
#include "place_recognition/global_bundle_adjustment.hpp"
#include "tracking/map.hpp"

namespace mspipe::slam {
namespace {

constexpr double kOmega = 2.0 * M_PI * 0.25;  // 15 breaths per minute
constexpr int kKeyframes = 8;
constexpr double kKeyframeInterval = 0.6;  // s: 8 keyframes span 1.2 cycles

Eigen::Isometry3d true_T_wc(int k) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(-0.02 + 0.04 * k / (kKeyframes - 1), 0.004 * std::sin(k), 0.0);
  T.linear() = Eigen::AngleAxisd(0.02 * (k - 3.5), Eigen::Vector3d::UnitY()).toRotationMatrix();
  return T;
}

struct BreathingMap {
  Map map;
  std::vector<KeyFramePtr> keyframes;
  std::vector<MapPointPtr> points;
  std::vector<Eigen::Vector3d> true_rest;
  std::vector<PointMotionPtr> motions;

  // Points on a floor 10 cm ahead, moving 5 mm along the viewing axis with a
  // phase that varies across the floor (the tissue does not move as one).
  explicit BreathingMap(std::uint32_t seed) {
    auto camera = std::make_shared<const SlamCamera>(make_slam_camera(testing::pinhole_test_model(), 0.05, 40.0));
    auto pyramid = std::make_shared<const ScalePyramid>(ScalePyramid::make(8, 1.2));
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 8; ++j) {
        true_rest.emplace_back(-0.035 + 0.0078 * i, -0.025 + 0.0071 * j, 0.1 + 0.003 * std::cos(i + 2.0 * j));
        motions.push_back(std::make_shared<const PointMotion>(
            PointMotion::from_sinusoid(kOmega, Eigen::Vector3d::UnitZ(), 0.005, 0.3 * i - 0.2 * j)));
      }
    std::mt19937 rng(seed);
    std::normal_distribution<double> pixel_noise(0.0, 0.3);
    for (int k = 0; k < kKeyframes; ++k) {
      const double t = k * kKeyframeInterval;
      const Eigen::Isometry3d T_cw = true_T_wc(k).inverse();
      FeatureSet f;
      for (std::size_t i = 0; i < true_rest.size(); ++i) {
        const Eigen::Vector3d X = T_cw * (true_rest[i] + motions[i]->offset(t));
        const double u = camera->fx * X.x() / X.z() + camera->cx + pixel_noise(rng);
        const double v = camera->fy * X.y() / X.z() + camera->cy + pixel_noise(rng);
        f.keys_un.emplace_back(cv::Point2f(static_cast<float>(u), static_cast<float>(v)), 7.0f, 0.0f, 0.0f, 0);
        f.depth.push_back(static_cast<float>(X.z()));
        f.right_u.push_back(static_cast<float>(u - camera->bf / X.z()));
      }
      f.keys = f.keys_un;
      f.descriptors = cv::Mat::zeros(static_cast<int>(true_rest.size()), 32, CV_8U);
      f.rejected.assign(true_rest.size(), 0);
      f.grid.build(f.keys_un, *camera);
      auto kf =
          std::make_shared<KeyFrame>(map.new_keyframe_id(), static_cast<std::uint64_t>(k), t, camera, pyramid, f, T_cw);
      kf->origin = k == 0;
      map.add_keyframe(kf);
      keyframes.push_back(kf);
    }
    for (std::size_t i = 0; i < true_rest.size(); ++i) {
      points.push_back(std::make_shared<MapPoint>(map.new_point_id(), true_rest[i], keyframes[0], 0));
      map.add_point(points.back());
      for (const KeyFramePtr& kf : keyframes) map.add_observation(points.back(), kf, static_cast<int>(i));
      points.back()->motion = motions[i];
    }
    for (const KeyFramePtr& kf : keyframes) kf->update_connections();
  }

  // 2 mm of error on every rest position and every keyframe but the origin.
  void perturb(std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> mm(0.0, 0.002);
    for (const MapPointPtr& p : points) p->position += Eigen::Vector3d(mm(rng), mm(rng), mm(rng));
    for (std::size_t k = 1; k < keyframes.size(); ++k) {
      Eigen::Isometry3d T_wc = keyframes[k]->T_wc();
      T_wc.translation() += Eigen::Vector3d(mm(rng), mm(rng), mm(rng));
      keyframes[k]->set_pose(T_wc.inverse());
    }
  }
  double point_rms() const {
    double s = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) s += (points[i]->position - true_rest[i]).squaredNorm();
    return std::sqrt(s / static_cast<double>(points.size()));
  }
  double keyframe_rms() const {
    double s = 0.0;
    for (std::size_t k = 0; k < keyframes.size(); ++k)
      s += (keyframes[k]->center() - true_T_wc(static_cast<int>(k)).translation()).squaredNorm();
    return std::sqrt(s / static_cast<double>(keyframes.size()));
  }
};

TEST(GlobalBundleAdjustment, BreathingPointsAreAdjustedWithTheirMotion) {
  BreathingMap with(1);
  with.perturb(2);
  const double points_before = with.point_rms(), keyframes_before = with.keyframe_rms();
  const GlobalBundleAdjustmentResult r = global_bundle_adjustment(with.map, 20);
  ASSERT_TRUE(r.applied()) << r.message;
  EXPECT_EQ(r.keyframes, kKeyframes);
  EXPECT_EQ(r.points, 80);

  // The same observations with the tissue treated as static.
  BreathingMap without(1);
  for (const MapPointPtr& p : without.points) p->motion = nullptr;
  without.perturb(2);
  ASSERT_TRUE(global_bundle_adjustment(without.map, 20).applied());

  std::printf("rest positions %.3f -> %.3f mm (static: %.3f); keyframes %.3f -> %.3f mm (static: %.3f)\n",
              1e3 * points_before, 1e3 * with.point_rms(), 1e3 * without.point_rms(), 1e3 * keyframes_before,
              1e3 * with.keyframe_rms(), 1e3 * without.keyframe_rms());
  EXPECT_GT(points_before, 0.0025);
  EXPECT_LT(with.point_rms(), 0.0003);
  EXPECT_LT(with.keyframe_rms(), 0.0003);
  // Static points cannot follow 5 mm of motion: they settle at a mean, and the poses take the rest.
  EXPECT_GT(without.point_rms(), 0.001);
  EXPECT_GT(without.keyframe_rms(), 3.0 * with.keyframe_rms());
}

TEST(GlobalBundleAdjustment, RefusesNoIterationsAndLeavesASmallMapAlone) {
  Map map;
  EXPECT_THROW(global_bundle_adjustment(map, 0), std::invalid_argument);
  EXPECT_EQ(global_bundle_adjustment(map, 5).outcome, GlobalBundleAdjustmentResult::Outcome::kTooSmall);
}

TEST(MapPoint, MovesItsMotionWithAWorldCorrection) {
  MapPoint p(0, Eigen::Vector3d(0.0, 0.0, 0.1), nullptr, 0);
  p.motion =
      std::make_shared<const PointMotion>(PointMotion::from_sinusoid(kOmega, Eigen::Vector3d::UnitZ(), 0.004, 0.5));
  Sim3 S;
  S.s = 2.0;
  S.R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  S.t = Eigen::Vector3d(0.01, 0.0, 0.0);
  const double t = 1.3;
  const Eigen::Vector3d expected = S * p.position_at(t);
  p.move_with(S);
  EXPECT_LT((p.position_at(t) - expected).norm(), 1e-12);
  EXPECT_NEAR(p.motion->amplitude(), 0.008, 1e-12);
}

}  // namespace
}  // namespace mspipe::slam
