// Breathing inside the SLAM: point motions (known answers), bundle adjustment
// of a displaced point, and the whole RGB-D SLAM on the breathing synthetic
// scene against the generator's own breathing (rate, per-point amplitude) and
// camera path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "breathing/breathing_compensation.hpp"
#include "breathing/point_motion.hpp"
#include "geometry/bundle_adjustment.hpp"
#include "slam_test_support.hpp"

namespace mspipe::slam {
namespace {

TEST(PointMotion, SinusoidFormIsEquation71) {
  const double omega = 2 * M_PI * 0.25, phase = 0.7, a = 0.004;
  const Eigen::Vector3d u = Eigen::Vector3d(0.0, 0.6, 0.8);
  const PointMotion m = PointMotion::from_sinusoid(omega, u, a, phase);
  for (double t : {0.0, 0.3, 1.7, 5.2})
    EXPECT_LT((m.offset(t) - u * a * std::sin(omega * t + phase)).norm(), 1e-12) << "t = " << t;
  EXPECT_NEAR(m.amplitude(), a, 1e-12);
  Sim3 S;
  S.s = 2.0;
  S.R = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_LT((m.transformed(S).offset(1.1) - 2.0 * (S.R * m.offset(1.1))).norm(), 1e-12);
}

TEST(MotionField, NewPointsTakeTheirNeighbourhoodsMotion) {
  const double omega = 1.0;
  const auto up =
      std::make_shared<const PointMotion>(PointMotion::from_sinusoid(omega, Eigen::Vector3d::UnitZ(), 1, 0));
  std::vector<MotionField::Sample> samples;
  // Breathing tissue around x = 0, a static wall around x = 10.
  for (int i = 0; i < 4; ++i) samples.push_back({Eigen::Vector3d(0.1 * i, 0, 0), up});
  for (int i = 0; i < 4; ++i) samples.push_back({Eigen::Vector3d(10 + 0.1 * i, 0, 0), nullptr});
  const MotionField field(omega, samples, 4);
  const PointMotionPtr tissue = field.interpolate(Eigen::Vector3d(0.15, 0.05, 0));
  ASSERT_TRUE(tissue);
  EXPECT_NEAR(tissue->amplitude(), 1.0, 1e-9);
  EXPECT_FALSE(field.interpolate(Eigen::Vector3d(10.2, 0, 0))) << "a point on the static wall stays static";
  // Halfway with all eight neighbours: half the motion.
  const MotionField wide(omega, samples, 8);
  const PointMotionPtr middle = wide.interpolate(Eigen::Vector3d(5.15, 0, 0));
  ASSERT_TRUE(middle);
  EXPECT_NEAR(middle->amplitude(), 0.5, 0.02);
  EXPECT_THROW(MotionField(omega, samples, 0), std::invalid_argument);
}

TEST(BundleAdjustmentWithMotion, RestPositionOfADisplacedPointIsRecovered) {
  PinholeIntrinsics k;
  k.fx = k.fy = 500;
  k.cx = 320;
  k.cy = 240;
  const Eigen::Vector3d rest(0.01, -0.005, 0.08);
  BundleAdjustment ba(k);
  ba.add_point(rest + Eigen::Vector3d(0.002, -0.001, 0.004), false);
  for (int c = 0; c < 6; ++c) {
    Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
    T_cw.translation() = Eigen::Vector3d(-0.004 * c, 0.002 * c, 0);
    ba.add_camera(T_cw, true);
    // The point was 3 mm off its rest position at some views, as breathing tissue is.
    const Eigen::Vector3d d = Eigen::Vector3d(0, 0, 0.003 * std::sin(1.3 * c));
    const Eigen::Vector3d pc = T_cw * (rest + d);
    Observation o;
    o.camera = c;
    o.point = 0;
    o.pixel = Eigen::Vector2d(k.fx * pc.x() / pc.z() + k.cx, k.fy * pc.y() / pc.z() + k.cy);
    o.point_offset = d;
    ba.add_observation(o);
  }
  BundleAdjustmentOptions opts;
  opts.remove_outliers_and_refine = false;
  ba.solve(opts);
  EXPECT_LT((ba.point(0) - rest).norm(), 1e-6) << "the rest position, not a blur of the displaced ones";
}

TEST(BreathingCompensationOptions, ValidationNamesTheField) {
  BreathingCompensationOptions o;
  EXPECT_EQ(o.validate(), "");
  o.fit_after_s = 0;
  EXPECT_NE(o.validate().find("fit_after_s = 0"), std::string::npos) << o.validate();
  o = {};
  o.history_s = 1;
  EXPECT_NE(o.validate().find("history_s = 1"), std::string::npos) << o.validate();
  o = {};
  o.kinematic_smoothing_s = -1;
  EXPECT_NE(o.validate().find("kinematic_smoothing_s"), std::string::npos);
  EXPECT_THROW(BreathingCompensator{o}, std::invalid_argument);
}

struct BreathingRun {
  testing::TrajectoryError ate;
  testing::TrajectoryError online;  ///< the poses as tracked, before the end-of-run re-estimation
  std::vector<std::optional<Eigen::Isometry3d>> online_poses, final_poses;
  std::vector<Eigen::Isometry3d> groundtruth;
  double first_fit_s = -1.0;
  BreathingModel model;
  std::vector<std::pair<Eigen::Vector3d, double>> amplitudes;  // rest position, fitted amplitude
  std::string fit_log;                                         // one line per fit
};

BreathingRun run_breathing(const synthetic::SyntheticEndoscope& scene, bool with_model, int frames,
                           SensorMode mode = SensorMode::kRgbd) {
  SlamOptions o;
  o.relocalization = o.loop_closing = false;  // tracking and mapping alone
  o.mode = mode;
  o.mapping_thread = false;
  o.tracking.breathing.enabled = with_model;
  SlamSystem slam(o, testing::committed_vocabulary());
  std::vector<Eigen::Isometry3d> groundtruth;
  std::vector<std::optional<Eigen::Isometry3d>> online;
  for (int k = 0; k < frames; ++k) {
    const synthetic::SyntheticSample s = scene.render(static_cast<std::uint64_t>(k));
    const FrameResult f = slam.process(s.frame, &s.kinematics);
    groundtruth.push_back(s.groundtruth.T_world_camera);
    online.push_back(f.valid ? std::optional<Eigen::Isometry3d>(f.T_world_camera) : std::nullopt);
  }
  slam.finish();
  std::vector<std::optional<Eigen::Isometry3d>> estimate;
  for (const auto& [t, pose] : slam.frame_poses()) estimate.push_back(pose);
  BreathingRun r;
  r.ate = testing::trajectory_error(estimate, groundtruth, false);
  r.online = testing::trajectory_error(online, groundtruth, false);
  r.online_poses = online;
  r.final_poses = estimate;
  r.groundtruth = groundtruth;
  std::lock_guard<std::mutex> lock(slam.map().mutex());
  if (const BreathingCompensator* b = slam.tracker().breathing()) {
    r.model = b->model();
    r.first_fit_s = b->report().first_fit_time_s;
    for (const std::string& line : b->report().log) r.fit_log += line + "\n";
    for (const BreathingPoint& p : r.model.points)
      if (p.breathing) r.amplitudes.emplace_back(p.centre, p.amplitude);
  }
  return r;
}

// The fitted amplitudes' relative errors against the generator's a * w(x, y)
// at each breathing point's rest position, where that is at least 1 mm.
std::vector<double> amplitude_errors(const BreathingRun& r, const synthetic::SyntheticEndoscope& scene,
                                     const synthetic::SyntheticEndoscopeOptions& so) {
  std::vector<double> relative;
  for (const auto& [X, a] : r.amplitudes) {
    const double truth = so.breathing.amplitude_m * scene.scene().breathing_weight(X.x(), X.y());
    if (truth > 0.001) relative.push_back(std::abs(a - truth) / truth);
  }
  return relative;
}

double median_of(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

TEST(BreathingCompensation, RgbdSlamRecoversTheScenesBreathingAndTracksBetter) {
  if (!testing::committed_vocabulary()) GTEST_FAIL() << "the committed vocabulary is missing";
  synthetic::SyntheticEndoscopeOptions so = testing::static_scene_options(false);
  so.breathing.enabled = true;  // 15 breaths/min, 4 mm along +z (the generator's defaults)
  const synthetic::SyntheticEndoscope scene(so);
  constexpr int kFrames = 240;  // 8 s: two cycles
  const BreathingRun off = run_breathing(scene, false, kFrames);
  const BreathingRun on = run_breathing(scene, true, kFrames);
  ASSERT_TRUE(on.model.valid) << on.model.reason;

  // Rate within 2 % of the generator's.
  EXPECT_NEAR(on.model.rate_per_minute(), 60.0 * so.breathing.rate_hz, 0.02 * 60.0 * so.breathing.rate_hz);
  // Amplitudes within 10 % of the generator's a * w(x, y) at each point's rest position (median).
  const std::vector<double> relative = amplitude_errors(on, scene, so);
  ASSERT_GT(relative.size(), 50u);
  const double median_relative = median_of(relative);
  EXPECT_LT(median_relative, 0.10);
  // The model explains the tissue's motion: residuals far below treating it as static.
  EXPECT_LT(on.model.residual_rms_3d, 0.3 * on.model.static_rms_3d);
  // As tracked, frame by frame (what a robot acting during the run gets), from the first fit on.
  ASSERT_GT(on.first_fit_s, 0.0);
  const auto from_first_fit = [&](const BreathingRun& r) {
    const auto k = static_cast<std::ptrdiff_t>(std::ceil(on.first_fit_s * so.rate_hz));
    return testing::trajectory_error({r.online_poses.begin() + k, r.online_poses.end()},
                                     {r.groundtruth.begin() + k, r.groundtruth.end()}, false);
  };
  const testing::TrajectoryError online_on = from_first_fit(on), online_off = from_first_fit(off);
  // In the robot's world, unaligned (where an arm acting on the map would go): the fit moves the map
  // onto the measured poses' world, which the first measured pose alone placed millimetres off.
  const auto k_fit = static_cast<std::ptrdiff_t>(std::ceil(on.first_fit_s * so.rate_hz));
  const double unaligned_on = testing::unaligned_rmse({on.final_poses.begin() + k_fit, on.final_poses.end()},
                                                      {on.groundtruth.begin() + k_fit, on.groundtruth.end()});
  std::printf(
      "breathing: rate %.2f/min, median amplitude error %.1f %% over %zu points, residual %.2f mm "
      "(static %.2f mm); ATE %.2f mm with the model, %.2f mm without; as tracked %.2f / %.2f mm, from the "
      "first fit (%.1f s) on %.2f / %.2f mm; final, unaligned, from the first fit on %.2f mm\n",
      on.model.rate_per_minute(), 100 * median_relative, relative.size(), on.model.residual_rms_3d * 1000,
      on.model.static_rms_3d * 1000, on.ate.ate_rmse * 1000, off.ate.ate_rmse * 1000, on.online.ate_rmse * 1000,
      off.online.ate_rmse * 1000, on.first_fit_s, online_on.ate_rmse * 1000, online_off.ate_rmse * 1000,
      unaligned_on * 1000);
  EXPECT_LT(on.ate.ate_rmse, off.ate.ate_rmse) << "the model must lower the ATE against treating tissue as static";
  EXPECT_LT(online_on.ate_rmse, 0.5 * online_off.ate_rmse) << "and as tracked, once fitted";
  EXPECT_LT(unaligned_on, 0.001) << "the map must be in the measured poses' world after a fit";
}

// Monocular with the arm's poses (thesis chapter 7.1): the model fitted to the
// tracked points' rays, each frame's measured pose (1 mm, 0.2 deg of noise)
// corrected within its noise. Breathing at 15 per minute, 4 mm, on the ideal
// scene, 8 s. Measured (2026-12-25): rate 14.80 /min, median amplitude error
// 14 % (issue 26 aims at 10 %), ATE 0.51 mm against 2.14 mm without the model.
TEST(BreathingCompensation, MonocularSlamWithKinematicsRecoversTheScenesBreathingFromRays) {
  if (!testing::committed_vocabulary()) GTEST_FAIL() << "the committed vocabulary is missing";
  synthetic::SyntheticEndoscopeOptions so = testing::static_scene_options(false);
  so.breathing.enabled = true;
  const synthetic::SyntheticEndoscope scene(so);
  constexpr int kFrames = 240;
  const BreathingRun off = run_breathing(scene, false, kFrames, SensorMode::kMonocular);
  const BreathingRun on = run_breathing(scene, true, kFrames, SensorMode::kMonocular);
  std::printf("%s", on.fit_log.c_str());
  ASSERT_TRUE(on.model.valid);
  // Rate within 2 % of the generator's.
  EXPECT_NEAR(on.model.rate_per_minute(), 60.0 * so.breathing.rate_hz, 0.02 * 60.0 * so.breathing.rate_hz);
  const std::vector<double> relative = amplitude_errors(on, scene, so);
  ASSERT_GT(relative.size(), 50u);
  const double median_relative = median_of(relative);
  std::printf(
      "monocular breathing: rate %.2f/min, median amplitude error %.1f %% over %zu points, ray residual %.2f mm "
      "(static %.2f mm); ATE %.2f mm with the model, %.2f mm without; as tracked %.2f / %.2f mm; first fit %.1f s\n",
      on.model.rate_per_minute(), 100 * median_relative, relative.size(), on.model.residual_rms_3d * 1000,
      on.model.static_rms_3d * 1000, on.ate.ate_rmse * 1000, off.ate.ate_rmse * 1000, on.online.ate_rmse * 1000,
      off.online.ate_rmse * 1000, on.first_fit_s);
  EXPECT_LT(median_relative, 0.20);
  EXPECT_LT(on.model.residual_rms_3d, 0.5 * on.model.static_rms_3d);
  EXPECT_LT(on.ate.ate_rmse, 0.5 * off.ate.ate_rmse)
      << "the model must lower the ATE well below treating tissue as static";
}

}  // namespace
}  // namespace mspipe::slam
