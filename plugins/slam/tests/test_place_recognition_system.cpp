// Relocalisation and loop closing plugged into the whole SLAM (SlamSystem),
// on frames rendered along the loop path: where the path comes back to its
// start the map is joined to its first keyframes (by the loop closer, or
// already by local-map tracking), and no false loop is closed.
#include <gtest/gtest.h>

#include <cstdio>
#include <mutex>
#include <optional>

#include "path_scene.hpp"
#include "place_recognition/loop_closer.hpp"
#include "place_recognition/relocalizer.hpp"
#include "slam_system.hpp"

namespace mspipe::slam {
namespace {

struct SystemRun {
  std::vector<std::optional<Eigen::Isometry3d>> estimate;
  std::vector<Eigen::Isometry3d> truth;
  LoopClosingStats loops;
  RelocalizationStats relocalization;
  std::size_t tracked = 0;
  /// Keyframes of the second turn covisible with those of the first 10 frames.
  std::size_t revisit_keyframes_joined = 0;
};

Frame path_frame(const testing::RenderedView& view, std::uint64_t index, double timestamp, bool rgbd) {
  Frame f;
  f.index = index;
  f.timestamp = timestamp;
  f.source = "loop path";
  f.image = view.colour;
  if (rgbd) f.depth = view.depth;
  f.camera = testing::test_renderer().camera();
  return f;
}

SystemRun run_system(SensorMode mode, int frames_per_turn, double turns, bool loop_closing) {
  SlamOptions o;
  o.mode = mode;
  o.mapping_thread = false;  // deterministic
  auto vocabulary = std::make_shared<const BowVocabulary>(testing::test_vocabulary());
  o.loop_closing = loop_closing;  // relocalization: on (the default)
  SlamSystem slam(o, vocabulary);
  const testing::LoopPath path;
  SystemRun run;
  const int n = static_cast<int>(std::lround(frames_per_turn * turns));
  for (int k = 0; k < n; ++k) {
    const testing::RenderedView& view = testing::render_on_path(path, 2 * M_PI * k / frames_per_turn);
    slam.process(path_frame(view, static_cast<std::uint64_t>(k), k / 30.0, mode == SensorMode::kRgbd));
    run.truth.push_back(view.T_world_camera);
  }
  slam.finish();
  for (const auto& [t, pose] : slam.frame_poses()) {
    run.estimate.push_back(pose);
    run.tracked += pose.has_value();
  }
  if (slam.loop_closer()) run.loops = slam.loop_closer()->stats();
  {
    std::lock_guard<std::mutex> lock(slam.map().mutex());
    for (const KeyFramePtr& k : slam.map().keyframes()) {
      if (k->bad() || k->frame_id < static_cast<std::uint64_t>(frames_per_turn)) continue;
      bool joined = false;
      for (const auto& [id, entry] : k->connections()) joined = joined || entry.first->frame_id < 10;
      run.revisit_keyframes_joined += joined;
    }
  }
  run.relocalization = slam.relocalizer()->stats();
  return run;
}

double frame_ate(const SystemRun& r, bool sim3) {
  std::vector<Eigen::Vector3d> e, g;
  for (std::size_t i = 0; i < r.estimate.size(); ++i) {
    if (!r.estimate[i]) continue;
    e.push_back(r.estimate[i]->translation());
    g.push_back(r.truth[i].translation());
  }
  return testing::ate_rmse(e, g, sim3);
}

// With exact depth the SLAM drifts by well under a millimetre, so as the path
// returns, local-map tracking re-finds the start's points (the views are wide
// against the path) and links the new keyframes to the first ones before a
// loop can be detected: the closer then finds only unconnected candidates of
// other places (4-8 BoW matches) and must reject them. A loop closure is
// accepted as the other way of joining the map.
TEST(PlaceRecognitionSystem, RgbdReturnToTheStartIsJoinedWithoutAFalseLoop) {
  const SystemRun with = run_system(SensorMode::kRgbd, 100, 1.25, true);
  const SystemRun without = run_system(SensorMode::kRgbd, 100, 1.25, false);
  EXPECT_EQ(with.tracked, with.estimate.size());
  EXPECT_GT(with.loops.keyframes, 10u) << "the loop closer saw no keyframes";
  EXPECT_TRUE(with.revisit_keyframes_joined > 0 || !with.loops.loops.empty())
      << "the second turn is neither linked to the first keyframes nor loop-closed with them";
  for (const LoopClosure& c : with.loops.loops) EXPECT_LT(c.translation_m, 0.005) << "a false loop moved the map";
  const double ate_with = frame_ate(with, false), ate_without = frame_ate(without, false);
  std::printf(
      "SLAM rgbd loop: %zu loops, %zu second-turn keyframes joined to the first; ATE %.3f mm with loop "
      "closing, %.3f mm without\n",
      with.loops.loops.size(), with.revisit_keyframes_joined, ate_with * 1000, ate_without * 1000);
  EXPECT_LT(ate_with, 0.001);
  EXPECT_LE(ate_with, ate_without * 1.05 + 1e-5);
}

}  // namespace
}  // namespace mspipe::slam
