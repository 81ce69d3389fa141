// Tracking time per frame of slam.orb's SLAM on the synthetic endoscope
// (640x480, 1000 features, rigid scene), monocular with kinematics, stereo and
// RGB-D: median and 95th percentile of the per-frame tracking time (feature
// extraction, stereo matching, tracking; local mapping inline and timed
// apart), the mean local-mapping time per keyframe, and the accuracy reached.
//   mspipe_bench_slam [frames=300]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "mspipe/statistics.hpp"
#include "slam_test_support.hpp"

namespace {

using mspipe::percentile;
using mspipe::slam::FrameResult;
using mspipe::slam::SensorMode;
using mspipe::slam::SlamOptions;
using mspipe::slam::SlamSystem;

void run(const char* name, SensorMode mode, bool stereo_scene, bool kinematics, int frames) {
  namespace t = mspipe::slam::testing;
  const mspipe::synthetic::SyntheticEndoscope scene(t::static_scene_options(stereo_scene));
  SlamOptions o;
  o.relocalization = o.loop_closing = false;  // tracking and mapping alone
  o.mode = mode;
  o.mapping_thread = false;
  SlamSystem slam(o, t::committed_vocabulary());
  std::vector<double> track_ms, mapping_ms;
  std::vector<Eigen::Isometry3d> gt;
  std::size_t first_init = static_cast<std::size_t>(frames);
  for (int k = 0; k < frames; ++k) {
    mspipe::synthetic::SyntheticSample s = scene.render(static_cast<std::uint64_t>(k));
    if (mode != SensorMode::kRgbd) s.frame.depth = cv::Mat();
    const FrameResult r = slam.process(s.frame, kinematics ? &s.kinematics : nullptr);
    if (r.initialized_here && first_init == static_cast<std::size_t>(frames)) first_init = static_cast<std::size_t>(k);
    track_ms.push_back(r.time_ms);
    if (r.mapping_ms > 0) mapping_ms.push_back(r.mapping_ms);
    gt.push_back(s.groundtruth.T_world_camera);
  }
  slam.finish();
  std::vector<std::optional<Eigen::Isometry3d>> est;
  std::size_t tracked = 0;
  for (const auto& [ts, p] : slam.frame_poses()) {
    est.push_back(p);
    if (p && est.size() - 1 >= first_init) ++tracked;
  }
  const auto se3 = t::trajectory_error(est, gt, false);
  const auto sim3 = t::trajectory_error(est, gt, true);
  const double distance = t::distance_travelled(gt, first_init < gt.size() ? first_init : 0);
  double mapping_mean = 0;
  for (double m : mapping_ms) mapping_mean += m;
  if (!mapping_ms.empty()) mapping_mean /= static_cast<double>(mapping_ms.size());
  std::printf(
      "%-22s frames %d  track median %6.2f ms  p95 %6.2f ms  | mapping %6.1f ms/keyframe (%zu)  | tracked %zu/%zu "
      "after init (frame %zu)  keyframes %zu  points %zu  | ATE se3 %.3f mm (%.3f %% of %.1f mm)  sim3 scale %.4f  "
      "slam scale %.5f\n",
      name, frames, percentile(track_ms, 0.5), percentile(track_ms, 0.95), mapping_mean, mapping_ms.size(), tracked,
      static_cast<std::size_t>(frames) - first_init, first_init, slam.num_keyframes(), slam.num_points(),
      se3.ate_rmse * 1000, 100 * se3.ate_rmse / distance, distance * 1000, sim3.scale, slam.scale());
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 300;
  if (!mspipe::slam::testing::committed_vocabulary()) {
    std::fprintf(stderr, "the committed vocabulary plugins/slam/vocabulary/orb_k10_l4.msvoc is missing\n");
    return 1;
  }
  run("monocular+kinematics", SensorMode::kMonocular, false, true, frames);
  run("stereo", SensorMode::kStereo, true, false, frames);
  run("rgbd", SensorMode::kRgbd, false, false, frames);
  return 0;
}
