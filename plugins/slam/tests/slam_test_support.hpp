// Shared by the SLAM system tests: the vocabulary, runs of SlamSystem on the
// synthetic scene, and the trajectory error against ground truth (rigid or
// similarity Umeyama alignment, as eval.trajectory does).
#pragma once

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "features/bow_vocabulary.hpp"
#include "features/orb_extractor.hpp"
#include "slam_system.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::slam::testing {

/// The committed vocabulary, or the file named by MSPIPE_SLAM_VOCABULARY when
/// set; null when missing (the tests then fail saying so).
inline std::shared_ptr<const BowVocabulary> committed_vocabulary() {
  static std::shared_ptr<const BowVocabulary> v;
  if (!v) {
    const char* override_path = std::getenv("MSPIPE_SLAM_VOCABULARY");
    const std::string path = override_path && *override_path
                                 ? std::string(override_path)
                                 : std::string(MSPIPE_SOURCE_DIR) + "/plugins/slam/vocabulary/orb_k10_l4.msvoc";
    if (!std::filesystem::exists(path)) return nullptr;
    v = std::make_shared<const BowVocabulary>(BowVocabulary::load(path));
  }
  return v;
}

inline synthetic::SyntheticEndoscopeOptions static_scene_options(bool stereo) {
  synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
  o.seed = 3;
  o.stereo = stereo;
  o.instruments = 0;            // no moving objects
  o.breathing.enabled = false;  // rigid scene
  o.tof = false;
  o.gt_points = 0;
  return o;
}

struct RunResult {
  std::vector<FrameResult> frames;
  std::vector<Eigen::Isometry3d> groundtruth;              ///< per frame, T_world_camera
  std::vector<std::optional<Eigen::Isometry3d>> estimate;  ///< final, per frame
  double scale = 0.0, initial_scale = 0.0;
  std::size_t keyframes = 0, points = 0;
  int initializations = 0;
};

/// Runs the SLAM (inline mapping: deterministic; tracking and mapping alone,
/// without relocalisation and loop closing) on frames [0, n) of the scene;
/// with `drop_mask` the SLAM is not told where the instruments are.
inline RunResult run_on_scene(const synthetic::SyntheticEndoscope& scene, SlamOptions options, int n,
                              bool with_kinematics, bool drop_mask = false) {
  options.mapping_thread = false;
  options.relocalization = options.loop_closing = false;
  SlamSystem slam(options, committed_vocabulary());
  RunResult r;
  for (int k = 0; k < n; ++k) {
    synthetic::SyntheticSample s = scene.render(static_cast<std::uint64_t>(k));
    if (options.mode != SensorMode::kRgbd) s.frame.depth = cv::Mat();
    if (drop_mask) s.frame.mask = cv::Mat();
    r.frames.push_back(slam.process(s.frame, with_kinematics ? &s.kinematics : nullptr));
    r.groundtruth.push_back(s.groundtruth.T_world_camera);
  }
  slam.finish();
  for (const auto& [t, pose] : slam.frame_poses()) r.estimate.push_back(pose);
  r.scale = slam.scale();
  r.initial_scale = slam.initial_scale();
  r.keyframes = slam.num_keyframes();
  r.points = slam.num_points();
  r.initializations = slam.initializations();
  return r;
}

struct TrajectoryError {
  double ate_rmse = 0.0;  ///< m, after alignment
  double scale = 1.0;     ///< of the sim3 alignment (1 for se3)
  std::size_t pairs = 0;
};

/// ATE of the estimated camera centres against ground truth after Umeyama
/// alignment (with_scale: Sim(3)); only frames with an estimate.
inline TrajectoryError trajectory_error(const std::vector<std::optional<Eigen::Isometry3d>>& estimate,
                                        const std::vector<Eigen::Isometry3d>& groundtruth, bool with_scale) {
  std::vector<Eigen::Vector3d> e, g;
  for (std::size_t i = 0; i < estimate.size() && i < groundtruth.size(); ++i) {
    if (!estimate[i]) continue;
    e.push_back(estimate[i]->translation());
    g.push_back(groundtruth[i].translation());
  }
  TrajectoryError out;
  out.pairs = e.size();
  if (e.size() < 3) return out;
  Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(e.size())), dst(3, static_cast<Eigen::Index>(e.size()));
  for (std::size_t i = 0; i < e.size(); ++i) {
    src.col(static_cast<Eigen::Index>(i)) = e[i];
    dst.col(static_cast<Eigen::Index>(i)) = g[i];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, with_scale);
  out.scale = std::cbrt(T.topLeftCorner<3, 3>().determinant());
  double sum = 0.0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    const Eigen::Vector3d a = T.topLeftCorner<3, 3>() * e[i] + T.topRightCorner<3, 1>();
    sum += (a - g[i]).squaredNorm();
  }
  out.ate_rmse = std::sqrt(sum / static_cast<double>(e.size()));
  return out;
}

/// RMS of the estimated centres against ground truth without any alignment
/// (both in the robot's world frame).
inline double unaligned_rmse(const std::vector<std::optional<Eigen::Isometry3d>>& estimate,
                             const std::vector<Eigen::Isometry3d>& groundtruth) {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < estimate.size() && i < groundtruth.size(); ++i) {
    if (!estimate[i]) continue;
    sum += (estimate[i]->translation() - groundtruth[i].translation()).squaredNorm();
    ++n;
  }
  return n > 0 ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

/// Length of the ground-truth camera path over the frames from `first` on.
inline double distance_travelled(const std::vector<Eigen::Isometry3d>& groundtruth, std::size_t first = 0) {
  double d = 0.0;
  for (std::size_t i = first + 1; i < groundtruth.size(); ++i)
    d += (groundtruth[i].translation() - groundtruth[i - 1].translation()).norm();
  return d;
}

/// A path over the same place again and again (the soak, the boundedness
/// test): the scene's frames 0 .. half-1 forwards, then back to 1, and again;
/// a lap is 2 (half - 1) frames and no frame is shown twice in a row.
/// Returns the scene frame to render as the k-th frame of the run.
inline std::uint64_t revisiting_path_frame(std::uint64_t k, std::uint64_t half) {
  const std::uint64_t last = half - 1, lap = 2 * last;
  const std::uint64_t m = k % lap;
  return m <= last ? m : lap - m;
}

/// Index of the frame where the map was first initialised (frames.size() if never).
inline std::size_t first_initialized(const std::vector<FrameResult>& frames) {
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (frames[i].initialized_here) return i;
  return frames.size();
}

}  // namespace mspipe::slam::testing
