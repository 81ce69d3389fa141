// The whole SLAM on the synthetic endoscope (rigid scene; instruments only
// where a test says so), against the generator's ground truth. The 300-frame
// figures of docs/slam.md come from the canned pipelines; these runs are
// shorter to stay fast.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "slam_test_support.hpp"

namespace mspipe::slam {
namespace {

using testing::distance_travelled;
using testing::first_initialized;
using testing::run_on_scene;
using testing::trajectory_error;

constexpr int kFrames = 150;

double tracked_fraction_after_init(const testing::RunResult& r) {
  const std::size_t first = first_initialized(r.frames);
  if (first >= r.frames.size()) return 0.0;
  std::size_t tracked = 0;
  for (std::size_t i = first; i < r.frames.size(); ++i)
    if (r.estimate[i]) ++tracked;
  return static_cast<double>(tracked) / static_cast<double>(r.frames.size() - first);
}

class SlamSynthetic : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!testing::committed_vocabulary()) GTEST_FAIL() << "the committed vocabulary is missing";
  }
};

TEST_F(SlamSynthetic, MonocularWithKinematicsIsMetricAndAccurate) {
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(false));
  SlamOptions o;
  o.mode = SensorMode::kMonocular;
  const testing::RunResult r = run_on_scene(scene, o, kFrames, true);
  const std::size_t first = first_initialized(r.frames);
  ASSERT_LT(first, 30u) << "monocular initialisation took too long";
  EXPECT_EQ(r.initializations, 1);
  EXPECT_GE(tracked_fraction_after_init(r), 0.98);
  const double distance = distance_travelled(r.groundtruth, first);
  const auto sim3 = trajectory_error(r.estimate, r.groundtruth, true);
  const auto se3 = trajectory_error(r.estimate, r.groundtruth, false);
  EXPECT_NEAR(sim3.scale, 1.0, 0.03) << "scale error";
  EXPECT_LT(se3.ate_rmse, 0.015 * distance) << "ATE " << se3.ate_rmse << " m over " << distance << " m";
  // Expressed in the robot's world frame: close to ground truth without alignment.
  EXPECT_LT(testing::unaligned_rmse(r.estimate, r.groundtruth), 0.03 * distance + 0.001);
  EXPECT_GT(r.keyframes, 3u);
  EXPECT_GT(r.points, 500u);
}

// The frames seen before the monocular map exists get their poses once it
// does (init_backfill_frames): every one of them, in the robot's world, as
// close to the ground truth as the tracked frames after them, and only in the
// final trajectory (the online pose of a frame is what was known then).
TEST_F(SlamSynthetic, FramesBeforeTheMonocularMapArePosedOnceItExists) {
  synthetic::SyntheticEndoscopeOptions so = testing::static_scene_options(false);
  so.seed = 4;
  so.instruments = 3;
  so.instrument_spread = -1;  // the map waits a few frames for parallax beside them
  const synthetic::SyntheticEndoscope scene(so);
  SlamOptions o;
  o.mode = SensorMode::kMonocular;
  o.tracking.init_backfill_frames = 0;
  const testing::RunResult without = run_on_scene(scene, o, 60, true, true);
  o.tracking.init_backfill_frames = SlamOptions().tracking.init_backfill_frames;
  const testing::RunResult with = run_on_scene(scene, o, 60, true, true);
  const std::size_t first = first_initialized(with.frames);
  ASSERT_EQ(first, first_initialized(without.frames));
  ASSERT_GE(first, 3u) << "this scene must make the map wait";
  ASSERT_LT(first, 40u);
  std::vector<std::optional<Eigen::Isometry3d>> before(with.estimate.size()), after(with.estimate.size());
  for (std::size_t i = 0; i < first; ++i) {
    EXPECT_FALSE(without.estimate[i].has_value()) << "frame " << i << " has a pose without the backfill";
    EXPECT_FALSE(with.frames[i].valid) << "frame " << i << ": the online pose cannot come from a later map";
    EXPECT_TRUE(with.estimate[i].has_value()) << "frame " << i << " before the map at " << first << " has no pose";
    before[i] = with.estimate[i];
  }
  for (std::size_t i = first; i < std::min<std::size_t>(first + 20, with.estimate.size()); ++i)
    after[i] = with.estimate[i];
  const double before_error = testing::unaligned_rmse(before, with.groundtruth);
  const double after_error = testing::unaligned_rmse(after, with.groundtruth);
  std::printf("map at frame %zu; centre error (robot world) before it %.3f mm, the next 20 frames %.3f mm\n", first,
              1e3 * before_error, 1e3 * after_error);
  EXPECT_LT(before_error, 2.0 * after_error + 2e-4);
  // The tracked frames are the same: the backfill only adds poses.
  for (std::size_t i = first; i < with.frames.size(); ++i)
    EXPECT_EQ(with.frames[i].valid, without.frames[i].valid) << i;
}

// During the initialisation too the filters judge each frame against the one
// before it: on the pair (first view, current) the epipolar filter's F or H
// took the parallax being built up for motion and starved the initialiser
// (this scene: frame 186 instead of 8 in the 300-frame pipeline).
TEST_F(SlamSynthetic, EpipolarFilterDoesNotDelayMonocularInitialisation) {
  synthetic::SyntheticEndoscopeOptions so = testing::static_scene_options(false);
  so.seed = 4;
  so.instruments = 3;
  so.instrument_spread = -1;  // shafts across the view: ~20 % of it
  const synthetic::SyntheticEndoscope scene(so);
  SlamOptions o;
  o.mode = SensorMode::kMonocular;
  const std::size_t unfiltered = first_initialized(run_on_scene(scene, o, 40, true, true).frames);
  o.filters.filters = {"epipolar"};
  const testing::RunResult r = run_on_scene(scene, o, 40, true, true);
  const std::size_t filtered = first_initialized(r.frames);
  ASSERT_LT(unfiltered, 30u);
  EXPECT_LE(filtered, unfiltered + 5) << "unfiltered initialises at frame " << unfiltered;
  int rejected = 0;
  for (std::size_t i = filtered; i < r.frames.size(); ++i)
    for (int n : r.frames[i].rejected_by_filter) rejected += n;
  EXPECT_GT(rejected, 0) << "the filter runs once tracking";
}

// The next pyramid levels are a fallback for the initialisation: where level
// 0 has the matches (the static scene) the run is the level-0 run.
TEST_F(SlamSynthetic, InitialisationMatchesFinerLevelsOnlyWhenLevelZeroIsShort) {
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(false));
  SlamOptions o;
  o.mode = SensorMode::kMonocular;
  o.tracking.init_max_octave = 0;
  const testing::RunResult level0 = run_on_scene(scene, o, 40, true, true);
  o.tracking.init_max_octave = 1;
  const testing::RunResult fallback = run_on_scene(scene, o, 40, true, true);
  const std::size_t first = first_initialized(level0.frames);
  ASSERT_LT(first, 30u);
  EXPECT_EQ(first_initialized(fallback.frames), first);
  ASSERT_EQ(fallback.estimate.size(), level0.estimate.size());
  for (std::size_t i = 0; i < level0.estimate.size(); ++i) {
    ASSERT_EQ(fallback.estimate[i].has_value(), level0.estimate[i].has_value()) << i;
    if (level0.estimate[i]) {
      EXPECT_TRUE(fallback.estimate[i]->matrix() == level0.estimate[i]->matrix()) << i;
    }
  }
}

TEST_F(SlamSynthetic, MonocularWithoutKinematicsHasUnitMedianDepth) {
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(false));
  SlamOptions o;
  const testing::RunResult r = run_on_scene(scene, o, 100, false);
  const std::size_t first = first_initialized(r.frames);
  ASSERT_LT(first, 30u);
  EXPECT_GE(tracked_fraction_after_init(r), 0.98);
  // Median depth 1 instead of ~7 cm: the scale is about 1/14, arbitrary.
  const auto sim3 = trajectory_error(r.estimate, r.groundtruth, true);
  EXPECT_LT(sim3.scale, 0.2);
  EXPECT_LT(sim3.ate_rmse, 0.01 * distance_travelled(r.groundtruth, first));
}

TEST_F(SlamSynthetic, StereoTracksEveryFrame) {
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(true));
  SlamOptions o;
  o.mode = SensorMode::kStereo;
  const testing::RunResult r = run_on_scene(scene, o, kFrames, false);
  EXPECT_EQ(first_initialized(r.frames), 0u);
  EXPECT_EQ(tracked_fraction_after_init(r), 1.0);
  const auto se3 = trajectory_error(r.estimate, r.groundtruth, false);
  std::printf("stereo: ATE %.4f mm over %.2f mm travelled, %zu keyframes, %zu points\n", se3.ate_rmse * 1000,
              distance_travelled(r.groundtruth) * 1000, r.keyframes, r.points);
  // 1 % of the distance, not RGB-D's 0.5 %: the stereo depths are matched,
  // not rendered (median relative error up to 0.5 %, about 0.35 mm at the
  // scene's 7 cm, see StereoMatching.MatchesRenderedDepthOnTheSyntheticEndoscope),
  // and fewer features get one (about 400 map points against 1200). Measured:
  // 0.164 mm over 30.1 mm (0.55 %) against RGB-D's 0.032 mm (0.1 %, exact
  // depth) on the same path; a drifting map still fails it.
  EXPECT_LT(se3.ate_rmse, 0.01 * distance_travelled(r.groundtruth));
  EXPECT_DOUBLE_EQ(r.scale, 1.0);
}

TEST_F(SlamSynthetic, RgbdTracksEveryFrame) {
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(false));
  SlamOptions o;
  o.mode = SensorMode::kRgbd;
  const testing::RunResult r = run_on_scene(scene, o, kFrames, false);
  EXPECT_EQ(first_initialized(r.frames), 0u);
  EXPECT_EQ(tracked_fraction_after_init(r), 1.0);
  const auto se3 = trajectory_error(r.estimate, r.groundtruth, false);
  std::printf("rgbd: ATE %.4f mm over %.2f mm travelled, %zu keyframes, %zu points\n", se3.ate_rmse * 1000,
              distance_travelled(r.groundtruth) * 1000, r.keyframes, r.points);
  EXPECT_LT(se3.ate_rmse, 0.005 * distance_travelled(r.groundtruth));
}

TEST_F(SlamSynthetic, StereoWithKinematicsStartsInTheRobotFrame) {
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(true));
  SlamOptions o;
  o.mode = SensorMode::kStereo;
  const testing::RunResult r = run_on_scene(scene, o, 40, true);
  ASSERT_TRUE(r.estimate[0]);
  // The first pose is the measured one (1 mm, 0.2 deg noise).
  EXPECT_LT((r.estimate[0]->translation() - r.groundtruth[0].translation()).norm(), 0.005);
  EXPECT_LT(testing::unaligned_rmse(r.estimate, r.groundtruth), 0.005);
}

// A blackout ends where the vocabulary cannot find the view (told to need
// more matches than a frame has): the arm's measured pose relocalises the
// monocular map (in the robot's world with kinematics) at the return;
// without kinematics nothing does.
TEST_F(SlamSynthetic, ArmPoseRelocalisesWhenTheVocabularyCannot) {
  synthetic::SyntheticEndoscopeOptions so = testing::static_scene_options(false);
  so.interruption.kind = synthetic::InterruptionKind::kBlackout;
  so.interruption.start_s = 3.0;
  so.interruption.end_s = 4.0;
  const synthetic::SyntheticEndoscope scene(so);
  for (const bool with_kinematics : {true, false}) {
    SlamOptions o;
    o.mode = SensorMode::kMonocular;  // its map outgrows 5 keyframes (a younger one is dropped when lost)
    o.mapping_thread = false;
    o.loop_closing = false;
    o.relocalizer.min_bow_matches = 100000;  // the vocabulary never relocalises
    o.tracking.new_map_after_lost_s = -1;    // stay in the map
    SlamSystem slam(o, testing::committed_vocabulary());
    std::vector<Eigen::Isometry3d> truth;
    std::vector<double> stamps;
    for (std::uint64_t k = 0; k < 160; ++k) {
      synthetic::SyntheticSample s = scene.render(k);
      s.frame.depth = cv::Mat();
      slam.process(s.frame, with_kinematics ? &s.kinematics : nullptr);
      truth.push_back(s.groundtruth.T_world_camera);
      stamps.push_back(s.frame.timestamp);
    }
    slam.finish();
    const SlamStatistics stats = slam.statistics();
    const std::vector<TumRow> poses = slam.frame_poses();
    int after = 0, posed_after = 0, first_posed = -1;
    double worst_m = 0.0;
    for (std::size_t k = 0; k < poses.size(); ++k) {
      if (stamps[k] < so.interruption.end_s) continue;
      ++after;
      if (!poses[k].T_world_camera) continue;
      ++posed_after;
      if (first_posed < 0) first_posed = after - 1;
      worst_m = std::max(worst_m, (poses[k].T_world_camera->translation() - truth[k].translation()).norm());
    }
    ASSERT_GT(after, 20);
    if (with_kinematics) {
      EXPECT_GE(stats.arm_relocalizations, 1);
      EXPECT_EQ(first_posed, 0);
      EXPECT_GE(static_cast<double>(posed_after) / after, 0.95);
      EXPECT_LT(worst_m, 0.003);  // the world is the arm's (1 mm, 0.2 deg of noise)
      std::printf(
          "arm-pose relocalisation: %d relocalisations, %d/%d frames posed after the return, worst %.2f mm; %d "
          "initialisations, %zu keyframes\n",
          stats.arm_relocalizations, posed_after, after, worst_m * 1000, stats.initializations, stats.keyframes);
    } else {
      EXPECT_EQ(stats.arm_relocalizations, 0);
      ASSERT_TRUE(stats.relocalization);
      EXPECT_EQ(stats.relocalization->successes, 0u);
    }
  }
}

TEST_F(SlamSynthetic, SequentialRunsAreIdentical) {
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(false));
  SlamOptions o;
  const testing::RunResult a = run_on_scene(scene, o, 60, true);
  const testing::RunResult b = run_on_scene(scene, o, 60, true);
  ASSERT_EQ(a.estimate.size(), b.estimate.size());
  for (std::size_t i = 0; i < a.estimate.size(); ++i) {
    ASSERT_EQ(a.estimate[i].has_value(), b.estimate[i].has_value()) << "frame " << i;
    if (a.estimate[i]) {
      EXPECT_TRUE(a.estimate[i]->isApprox(*b.estimate[i], 0.0)) << "frame " << i;
    }
  }
  EXPECT_EQ(a.points, b.points);
}

TEST_F(SlamSynthetic, MappingThreadTracksToo) {
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(true));
  SlamOptions o;
  o.relocalization = o.loop_closing = false;  // tracking and mapping alone
  o.mode = SensorMode::kStereo;
  o.mapping_thread = true;
  SlamSystem slam(o, testing::committed_vocabulary());
  std::vector<Eigen::Isometry3d> gt;
  for (int k = 0; k < 60; ++k) {
    synthetic::SyntheticSample s = scene.render(static_cast<std::uint64_t>(k));
    EXPECT_TRUE(slam.process(s.frame).valid) << "frame " << k;
    gt.push_back(s.groundtruth.T_world_camera);
  }
  slam.finish();
  std::vector<std::optional<Eigen::Isometry3d>> est;
  for (const auto& [t, p] : slam.frame_poses()) est.push_back(p);
  EXPECT_LT(trajectory_error(est, gt, false).ate_rmse, 0.005 * distance_travelled(gt) + 2e-4);
  EXPECT_GT(slam.mapping_stats().keyframes, 1u);
}

TEST_F(SlamSynthetic, MaskedPixelsCarryNoFeatures) {
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(true));
  SlamOptions o;
  o.relocalization = o.loop_closing = false;  // tracking and mapping alone
  o.mode = SensorMode::kStereo;
  o.mapping_thread = false;
  SlamSystem slam(o, testing::committed_vocabulary());
  synthetic::SyntheticSample s = scene.render(0);
  s.frame.mask = cv::Mat::zeros(s.frame.image.size(), CV_8UC1);
  s.frame.mask(cv::Rect(0, 0, s.frame.image.cols / 2, s.frame.image.rows)).setTo(255);
  const FrameResult r = slam.process(s.frame);
  EXPECT_GT(r.rejected_mask, 0);
  ASSERT_TRUE(r.valid);
  for (const ExportedPoint& p : slam.map_points()) {
    const Eigen::Vector3d Xc = r.T_world_camera.inverse() * p.position;
    const double u = s.frame.camera.fx * Xc.x() / Xc.z() + s.frame.camera.cx;
    EXPECT_GE(u, s.frame.image.cols / 2 - 1.0);  // every map point comes from the unmasked half
  }
}

TEST_F(SlamSynthetic, UnusableFramesGiveClearErrors) {
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(true));
  const synthetic::SyntheticSample s = scene.render(0);
  auto expect_error = [&](SensorMode mode, Frame f, const std::string& fragment) {
    SlamOptions o;
    o.relocalization = o.loop_closing = false;  // tracking and mapping alone
    o.mode = mode;
    o.mapping_thread = false;
    SlamSystem slam(o, testing::committed_vocabulary());
    try {
      slam.process(f);
      ADD_FAILURE() << "no error, expected: " << fragment;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  Frame f = s.frame;
  f.image = cv::Mat(f.image.size(), CV_32FC1, cv::Scalar(0));
  expect_error(SensorMode::kMonocular, f, "CV_32FC1");
  f = s.frame;
  f.camera = CameraModel{};
  expect_error(SensorMode::kMonocular, f, "missing or invalid camera model");
  f = s.frame;
  cv::resize(s.frame.right, f.right, cv::Size(320, 240));
  expect_error(SensorMode::kStereo, f, "stereo pair of different sizes");
  f = s.frame;
  f.depth = cv::Mat();
  expect_error(SensorMode::kRgbd, f, "rgbd mode needs a depth image");
  f = s.frame;
  f.right = cv::Mat();
  expect_error(SensorMode::kStereo, f, "stereo mode needs a right image");
  f = s.frame;
  f.T_left_right.linear() = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix();
  expect_error(SensorMode::kStereo, f, "rectified");
}

}  // namespace
}  // namespace mspipe::slam
