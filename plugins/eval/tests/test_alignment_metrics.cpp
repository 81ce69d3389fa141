#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "mspipe/error.hpp"
#include "mspipe/io/tum.hpp"
#include "trajectory_metrics.hpp"

namespace mspipe::eval {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

// A non-planar, non-collinear synthetic camera path at 10 Hz with changing orientation.
Trajectory synthetic(std::size_t n = 60) {
  Trajectory t;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = 0.1 * static_cast<double>(i);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(std::cos(s), 0.5 * std::sin(2 * s), 0.2 * s);
    T.linear() = (Eigen::AngleAxisd(0.3 * s, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(0.1 * std::sin(s), Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    t.poses.push_back({s, T});
  }
  return t;
}

// Every pose moved by x -> scale * R x + t (orientations rotated by R).
Trajectory transformed(const Trajectory& in, const Similarity3& s) {
  Trajectory out = in;
  for (auto& p : out.poses) p.T_world_camera = s.apply(p.T_world_camera);
  return out;
}

Similarity3 some_transform(double scale) {
  Similarity3 s;
  s.rotation = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  s.translation = Eigen::Vector3d(1.5, -2.0, 0.75);
  s.scale = scale;
  return s;
}

TEST(Alignment, Se3RecoversARigidTransform) {
  const Trajectory gt = synthetic();
  const Similarity3 truth = some_transform(1.0);
  // The estimate lives in another frame: estimate = truth^-1(gt).
  Similarity3 inverse;
  inverse.rotation = truth.rotation.transpose();
  inverse.translation = -(truth.rotation.transpose() * truth.translation);
  const Trajectory est = transformed(gt, inverse);
  const TrajectoryEvaluation r = evaluate_trajectory(gt, est);  // se3 by default
  EXPECT_EQ(r.matched, gt.poses.size());
  EXPECT_LT(r.ate.rmse, 1e-9);
  EXPECT_LT(r.ate.max, 1e-9);
  EXPECT_DOUBLE_EQ(r.scale, 1.0);
  EXPECT_LT((r.transform.rotation - truth.rotation).norm(), 1e-9);
  EXPECT_LT((r.transform.translation - truth.translation).norm(), 1e-9);
  EXPECT_LT(r.rpe_translation.rmse, 1e-9);
  EXPECT_LT(r.rpe_rotation_deg.rmse, 1e-5);
  EXPECT_DOUBLE_EQ(r.tracked_fraction, 1.0);
}

TEST(Alignment, Sim3RecoversTheScale) {
  const Trajectory gt = synthetic();
  // A monocular-like estimate: gt mapped by a similarity with scale 1/2.5.
  Similarity3 to_estimate = some_transform(1.0 / 2.5);
  const Trajectory est = transformed(gt, to_estimate);
  TrajectoryEvalOptions options;
  options.alignment = Alignment::kSim3;
  const TrajectoryEvaluation r = evaluate_trajectory(gt, est, options);
  EXPECT_NEAR(r.scale, 2.5, 1e-9);
  EXPECT_LT(r.ate.rmse, 1e-9);
  EXPECT_LT(r.rpe_translation.rmse, 1e-9);  // the aligned poses carry the scale
  // The aligned estimate is ground truth again, orientations included.
  for (std::size_t k = 0; k < r.aligned_estimate.poses.size(); ++k)
    EXPECT_TRUE(
        r.aligned_estimate.poses[k].T_world_camera.isApprox(r.matched_groundtruth.poses[k].T_world_camera, 1e-9));
  // SE(3) cannot absorb the scale.
  options.alignment = Alignment::kSE3;
  EXPECT_GT(evaluate_trajectory(gt, est, options).ate.rmse, 0.1);
}

TEST(Alignment, NoneOnAShiftedCopyGivesTheShift) {
  // Dyadic positions and shift: the subtraction is exact.
  Trajectory gt;
  for (int i = 0; i < 20; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.125 * i, 0.0625 * (i % 5), 0.25 * (i % 3));
    gt.poses.push_back({0.5 * i, T});
  }
  Trajectory est = gt;
  const Eigen::Vector3d shift(0.375, 0.5, 0.0);  // |shift| = 0.625
  for (auto& p : est.poses) p.T_world_camera.translation() += shift;
  TrajectoryEvalOptions options;
  options.alignment = Alignment::kNone;
  const TrajectoryEvaluation r = evaluate_trajectory(gt, est, options);
  EXPECT_EQ(r.ate.rmse, 0.625);
  EXPECT_EQ(r.ate.mean, 0.625);
  EXPECT_EQ(r.ate.median, 0.625);
  EXPECT_EQ(r.ate.max, 0.625);
  EXPECT_EQ(r.scale, 1.0);
  EXPECT_EQ(r.rpe_translation.rmse, 0.0);  // a constant shift has no relative error
  // se3 removes it.
  options.alignment = Alignment::kSE3;
  EXPECT_LT(evaluate_trajectory(gt, est, options).ate.rmse, 1e-12);
}

TEST(Rpe, TrajectoryAgainstItselfIsZero) {
  const Trajectory gt = synthetic();
  for (const DeltaUnit unit : {DeltaUnit::kFrames, DeltaUnit::kSeconds}) {
    TrajectoryEvalOptions options;
    options.alignment = Alignment::kNone;
    options.rpe_unit = unit;
    options.rpe_delta = unit == DeltaUnit::kFrames ? 3 : 1.0;
    const TrajectoryEvaluation r = evaluate_trajectory(gt, gt, options);
    EXPECT_GT(r.rpe_translation.count, 0u) << to_string(unit);
    EXPECT_EQ(r.rpe_translation.rmse, 0.0) << to_string(unit);
    EXPECT_LT(r.rpe_rotation_deg.rmse, 1e-6) << to_string(unit);
    EXPECT_EQ(r.ate.rmse, 0.0);
  }
}

TEST(Rpe, PairsAndAKnownRotationDrift) {
  // Ground truth: identity orientations; estimate: the same positions with a
  // yaw growing 0.5 degree per frame. Over d frames the rotation error is 0.5 d.
  std::vector<Eigen::Isometry3d> gt, est;
  std::vector<double> t;
  for (int i = 0; i < 30; ++i) {
    Eigen::Isometry3d Q = Eigen::Isometry3d::Identity();
    Q.translation() = Eigen::Vector3d(0.1 * i, 0.0, 0.0);
    Eigen::Isometry3d P = Q;
    P.linear() = Eigen::AngleAxisd(0.5 * i * kDegToRad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    gt.push_back(Q);
    est.push_back(P);
    t.push_back(0.1 * i);
  }
  const RelativePoseErrors frames = relative_pose_errors(gt, est, t, 4, DeltaUnit::kFrames);
  ASSERT_EQ(frames.rotation_deg.size(), 26u);  // i + 4 < 30
  for (double e : frames.rotation_deg) EXPECT_NEAR(e, 2.0, 1e-9);
  // 1 s = 10 frames at 10 Hz: pairs for t_i + 1 <= t_last = 2.9.
  const RelativePoseErrors seconds = relative_pose_errors(gt, est, t, 1.0, DeltaUnit::kSeconds);
  ASSERT_EQ(seconds.rotation_deg.size(), 20u);
  for (double e : seconds.rotation_deg) EXPECT_NEAR(e, 5.0, 1e-9);
  // The rotated frames also make the relative translations disagree.
  EXPECT_GT(seconds.translation_m.back(), 0.0);
}

TEST(Metrics, ErrorStatistics) {
  const ErrorStatistics s = error_statistics({3.0, 1.0, 4.0, 2.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);  // mean of the middle two, as numpy.median
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4.0));
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(error_statistics({5.0, 1.0, 2.0}).median, 2.0);
  EXPECT_TRUE(std::isnan(error_statistics({}).rmse));
}

TEST(Metrics, TrackedFraction) {
  // Ground truth at 10 Hz over 0..5.9 s; the estimate covers 1.0..3.9 s with every other pose lost.
  const Trajectory gt = synthetic(60);
  Trajectory est;
  for (std::size_t i = 10; i < 40; i += 2) est.poses.push_back(gt.poses[i]);
  est.poses.push_back(gt.poses[39]);
  const TrajectoryEvaluation r = evaluate_trajectory(gt, est);
  EXPECT_EQ(r.matched, 16u);
  EXPECT_EQ(r.groundtruth_in_span, 30u);
  EXPECT_DOUBLE_EQ(r.tracked_fraction, 16.0 / 30.0);
  // A stream's span can be wider than its tracked poses'.
  const TrajectoryEvaluation wide = evaluate_trajectory(gt, est, {}, EstimateSpan{0.0, 5.9});
  EXPECT_EQ(wide.groundtruth_in_span, 60u);
  EXPECT_DOUBLE_EQ(wide.tracked_fraction, 16.0 / 60.0);
}

TEST(Metrics, TooFewMatches) {
  const Trajectory gt = synthetic(10);
  Trajectory est;
  est.poses = {gt.poses[2], gt.poses[5]};
  try {
    evaluate_trajectory(gt, est);
    FAIL() << "expected TooFewMatches";
  } catch (const TooFewMatches& e) {
    EXPECT_EQ(e.matched(), 2u);
    EXPECT_NE(std::string(e.what()).find("0.02"), std::string::npos) << e.what();
  }
  // Shifted by 0.03 s: nothing within the default 0.02 s, everything within 0.05 s.
  est = gt;
  for (auto& p : est.poses) p.timestamp += 0.03;
  EXPECT_THROW(evaluate_trajectory(gt, est), TooFewMatches);
  TrajectoryEvalOptions options;
  options.max_difference_s = 0.05;
  EXPECT_EQ(evaluate_trajectory(gt, est, options).matched, 10u);
}

TEST(Options, ValidationNamesFieldValueAndBound) {
  TrajectoryEvalOptions o;
  EXPECT_EQ(o.validate(), "");
  o.max_difference_s = -0.5;
  ASSERT_NE(o.validate(), "");
  EXPECT_EQ(o.validate(), "max_difference_s = -0.5 must be > 0 (and finite)");
  o = {};
  o.rpe_delta = 0;
  EXPECT_EQ(o.validate(), "rpe_delta = 0 must be > 0 (and finite)");
  o = {};
  o.rpe_unit = DeltaUnit::kFrames;
  o.rpe_delta = 2.5;
  EXPECT_EQ(o.validate(), "rpe_delta = 2.5 must be a whole number >= 1 when rpe_unit is frames");
  EXPECT_THROW(evaluate_trajectory(synthetic(), synthetic(), o), std::invalid_argument);
}

TEST(Io, MalformedFileIsADataErrorWithTheLine) {
  const auto file = std::filesystem::temp_directory_path() / ("mspipe-eval-bad-" + std::to_string(::getpid()) + ".txt");
  {
    std::ofstream out(file);
    out << "# timestamp tx ty tz qx qy qz qw\n"
        << "1.0 0 0 0 0 0 0 1\n"
        << "1.1 0 0 0 0 0 1\n";  // 7 numbers
  }
  try {
    read_tum_trajectory(file);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.file(), file.string());
  }
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace mspipe::eval

namespace mspipe::eval {
namespace {

// The zero-motion figure is what evaluate_trajectory() gives an estimate that
// stands at one point (here a frozen copy of the first pose, nudged so that
// the alignment is defined), and the true path scores 0.
TEST(ZeroMotionAte, IsTheAteOfAnEstimateThatNeverMoves) {
  const Trajectory gt = synthetic();
  Trajectory frozen = gt;
  for (std::size_t i = 0; i < frozen.poses.size(); ++i) {
    frozen.poses[i].T_world_camera = gt.poses[0].T_world_camera;
    // 1e-7 m of spread, so that the alignment has points to fit.
    frozen.poses[i].T_world_camera.translation().x() += 1e-7 * static_cast<double>(i % 3);
  }
  const double expected = zero_motion_ate_rmse(gt);
  EXPECT_GT(expected, 0.3);
  for (Alignment a : {Alignment::kSE3, Alignment::kSim3}) {
    TrajectoryEvalOptions o;
    o.alignment = a;
    const TrajectoryEvaluation r = evaluate_trajectory(gt, frozen, o);
    // Under sim3 the scale lets the 1e-7 m spread fit a little of the path.
    EXPECT_NEAR(r.ate.rmse, expected, 1e-3) << to_string(a);
    EXPECT_LE(r.ate.rmse, expected + 1e-9) << to_string(a);
    EXPECT_NEAR(evaluate_trajectory(gt, gt, o).ate.rmse, 0.0, 1e-9);
  }
  Trajectory one;
  one.poses.push_back(gt.poses[0]);
  EXPECT_EQ(zero_motion_ate_rmse(one), 0.0);
}

}  // namespace
}  // namespace mspipe::eval

namespace mspipe::eval {
namespace {

// After the view's return at 3 s (ground truth at 10 Hz from 0 to 5.9 s): the
// estimate lost 2.0-3.35 s, so the first posed frame after the return is the
// fifth (3.4 s), and 26 of the 30 frames from 3.0 s on have a pose.
TEST(ViewReturn, CountsTheFramesAfterTheReturnAndTheWaitForAPose) {
  const Trajectory gt = synthetic(60);
  Trajectory est;
  for (const StampedPose& p : gt.poses)
    if (p.timestamp < 1.95 || p.timestamp > 3.35) est.poses.push_back({p.timestamp + 0.004, p.T_world_camera});
  const ViewReturn v = view_return(gt, est, 3.0 - 1e-9, 0.02);
  EXPECT_EQ(v.frames, 30u);  // 3.0 .. 5.9
  EXPECT_EQ(v.posed, 26u);   // 3.4 .. 5.9
  EXPECT_EQ(v.frames_to_pose, 4);
  EXPECT_NEAR(v.seconds_to_pose, 0.4, 1e-9);
  EXPECT_NEAR(v.posed_fraction(), 26.0 / 30.0, 1e-12);
  // Poses further than max_difference_s from a ground-truth stamp do not count.
  const ViewReturn strict = view_return(gt, est, 3.0 - 1e-9, 0.001);
  EXPECT_EQ(strict.posed, 0u);
  EXPECT_EQ(strict.frames_to_pose, -1);
  EXPECT_EQ(strict.seconds_to_pose, -1.0);
  // A return after the last frame: nothing to count.
  EXPECT_EQ(view_return(gt, est, 10.0, 0.02).frames, 0u);
  EXPECT_EQ(view_return(gt, est, 10.0, 0.02).posed_fraction(), 0.0);
}

}  // namespace
}  // namespace mspipe::eval
