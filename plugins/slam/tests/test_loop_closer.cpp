// Loop closing on maps built from ground truth with a drift that grows along
// a path revisiting its start: the loop is found where the path comes back,
// and the corrected map is closer to the truth than the drifted one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <vector>

#include "path_scene.hpp"
#include "place_recognition/loop_closer.hpp"

namespace mspipe::slam {
namespace {

using testing::LoopMapOptions;

struct LoopRun {
  LoopClosingStats stats;
  double ate_before = 0.0;   ///< just before the keyframe that closed the loop
  double ate_after = 0.0;    ///< at the end
  double ate_no_loop = 0.0;  ///< at the end, without loop closing
  std::uint64_t first_loop_keyframe = 0;
  int loop_weight = 0;     ///< covisibility between the two ends of the first loop, at the end
  bool loop_edge = false;  ///< the two ends are linked by a loop edge
};

LoopRun run_loop(const LoopMapOptions& o, const LoopClosingOptions& lo, bool compare_without_loops) {
  const bool sim3 = !lo.fix_scale;
  LoopRun run;
  {
    Map map;
    testing::GroundTruthMapper mapper(map, testing::test_vocabulary());
    LoopCloser closer(testing::test_vocabulary(), lo);
    std::size_t loops_seen = 0;
    testing::build_loop_map(mapper, o, [&](const KeyFramePtr& kf) {
      const double before = testing::keyframe_ate(map, mapper, sim3);
      closer.on_keyframe(kf, map);
      const LoopClosingStats s = closer.stats();
      if (s.loops.size() > loops_seen && loops_seen == 0) {
        run.ate_before = before;
        run.first_loop_keyframe = kf->id;
      }
      loops_seen = s.loops.size();
    });
    closer.finish();
    run.stats = closer.stats();
    run.ate_after = testing::keyframe_ate(map, mapper, sim3);
    std::lock_guard<std::mutex> lock(map.mutex());
    if (!run.stats.loops.empty()) {
      const KeyFramePtr a = map.keyframe(run.stats.loops[0].keyframe_id);
      const KeyFramePtr b = map.keyframe(run.stats.loops[0].loop_keyframe_id);
      if (a && b) {
        run.loop_weight = a->weight(b->id);
        run.loop_edge = a->loop_edges.count(b->id) > 0 && b->loop_edges.count(a->id) > 0;
      }
    }
  }
  if (compare_without_loops) {
    Map map;
    testing::GroundTruthMapper mapper(map, testing::test_vocabulary());
    testing::build_loop_map(mapper, o);
    run.ate_no_loop = testing::keyframe_ate(map, mapper, sim3);
  }
  return run;
}

LoopMapOptions drifting_loop(bool rgbd) {
  LoopMapOptions o;
  o.rgbd = rgbd;
  o.turns = 1.2;  // back at the start after 32 keyframes, then 6 more over known ground
  o.drift_angle_deg = 4.0;
  o.drift_shift = Eigen::Vector3d(0.012, -0.008, 0.004);
  o.drift_scale = rgbd ? 1.0 : 1.08;
  return o;
}

void expect_one_good_loop(const LoopRun& run, const char* what) {
  ASSERT_EQ(run.stats.loops.size(), 1u) << what;
  const LoopClosure& c = run.stats.loops.front();
  // Closed on the second turn, with a keyframe of the first few.
  EXPECT_GE(c.keyframe_id, 30u) << what;
  EXPECT_LE(c.loop_keyframe_id, 6u) << what;
  EXPECT_GE(c.matches, 40) << what;
  EXPECT_GT(c.fused, 40) << what;
  EXPECT_GT(c.essential_edges, c.keyframes - 1) << what;  // at least the spanning tree and the loop
  EXPECT_TRUE(c.global_ba_applied) << what;
  EXPECT_GT(c.translation_m, 0.005) << what;  // the drift at the end is ~15 mm
  // The fused points make the two ends covisible; the loop edge links them.
  EXPECT_GE(run.loop_weight, 15) << what;
  EXPECT_TRUE(run.loop_edge) << what;
  EXPECT_LT(run.ate_after, 0.3 * run.ate_before) << what << ": ATE " << run.ate_before << " -> " << run.ate_after;
  EXPECT_LT(run.ate_after, 0.0015) << what;
}

TEST(LoopCloser, RgbdLoopIsClosedAndLowersTheAte) {
  LoopClosingOptions lo;
  lo.fix_scale = true;
  const LoopRun run = run_loop(drifting_loop(true), lo, true);
  expect_one_good_loop(run, "rgbd");
  EXPECT_NEAR(run.stats.loops.front().scale, 1.0, 1e-12);
  EXPECT_LT(run.ate_after, 0.3 * run.ate_no_loop);
  RecordProperty("ate_before_mm", std::to_string(run.ate_before * 1000));
  RecordProperty("ate_after_mm", std::to_string(run.ate_after * 1000));
  RecordProperty("ate_without_loop_closing_mm", std::to_string(run.ate_no_loop * 1000));
  std::printf(
      "rgbd loop: keyframe %llu with %llu, ATE %.3f mm before, %.3f mm after (%.3f mm without loop closing); "
      "keyframe moved %.2f mm, %.3f deg; correction %.1f ms, global BA %.1f ms\n",
      static_cast<unsigned long long>(run.stats.loops[0].keyframe_id),
      static_cast<unsigned long long>(run.stats.loops[0].loop_keyframe_id), run.ate_before * 1000, run.ate_after * 1000,
      run.ate_no_loop * 1000, run.stats.loops[0].translation_m * 1000, run.stats.loops[0].rotation_deg,
      run.stats.loops[0].correction_ms, run.stats.loops[0].global_ba_ms);
}

TEST(LoopCloser, MonocularLoopCorrectsScaleDriftWithSim3) {
  LoopClosingOptions lo;
  lo.fix_scale = false;
  const LoopRun run = run_loop(drifting_loop(false), lo, false);
  expect_one_good_loop(run, "monocular");
  // The map around the keyframe that closed the loop had grown by the drift's
  // scale: the similarity from the loop's (true) scale into it says so.
  const LoopClosure& c = run.stats.loops.front();
  EXPECT_NEAR(c.scale, 1.0 + 0.08 * (static_cast<double>(c.keyframe_id) / 37.0), 0.01);
  std::printf("monocular loop: keyframe %llu with %llu, scale %.4f, ATE (sim3) %.3f mm before, %.3f mm after\n",
              static_cast<unsigned long long>(c.keyframe_id), static_cast<unsigned long long>(c.loop_keyframe_id),
              c.scale, run.ate_before * 1000, run.ate_after * 1000);
}

// A path that never comes back has no loop: no false closure.
TEST(LoopCloser, OpenPathHasNoLoop) {
  LoopMapOptions o = drifting_loop(true);
  o.turns = 0.8;
  LoopClosingOptions lo;
  lo.fix_scale = true;
  const LoopRun run = run_loop(o, lo, false);
  EXPECT_TRUE(run.stats.loops.empty());
  EXPECT_GT(run.stats.keyframes, 20u);
}

// In its own thread (parallel runs) the same loop is closed once the queue is drained.
TEST(LoopCloser, ThreadedClosesTheLoopToo) {
  LoopClosingOptions lo;
  lo.fix_scale = true;
  lo.threaded = true;
  const LoopRun run = run_loop(drifting_loop(true), lo, false);
  ASSERT_EQ(run.stats.loops.size(), 1u);
  EXPECT_LT(run.ate_after, 0.0015);
}

// Two maps of one scene (the Atlas, map.hpp): the first turn's start, then,
// after a loss, a second map in a world moved by a known similarity along the
// path's return to the start. Loop closing finds the place in the other map
// and merges them: the recovered similarity is the known one, and every
// keyframe ends in the first map's (the true) world.
struct MergeRun {
  LoopClosingStats stats;
  std::vector<MapMerge> merges;
  std::vector<std::uint32_t> maps;
  double worst_keyframe_error_m = 0.0;  // centres against the truth, no alignment
  std::size_t keyframes = 0;
};

MergeRun run_merge(bool rgbd, const Sim3& S_second_world) {
  MergeRun run;
  Map map;
  LoopClosingOptions lo;
  lo.fix_scale = rgbd;
  LoopCloser closer(testing::test_vocabulary(), lo);
  const testing::LoopPath path;
  const int per_turn = 32;
  const auto camera = testing::test_camera(testing::test_renderer().camera(), rgbd ? 0.08 : 0.0);
  std::map<std::uint64_t, Eigen::Isometry3d> truth;
  const auto add = [&](testing::GroundTruthMapper& mapper, int k, const Sim3& increment) {
    const testing::RenderedView& view = testing::render_on_path(path, 2 * M_PI * k / per_turn);
    SlamFrame frame =
        testing::make_frame(static_cast<std::uint64_t>(k), 0.1 * k, view.colour, rgbd ? view.depth : cv::Mat(), camera);
    const KeyFramePtr kf = mapper.add(std::move(frame), view.depth, view.T_world_camera, increment);
    truth[kf->id] = view.T_world_camera;
    closer.on_keyframe(kf, map);
  };
  testing::GroundTruthMapper first(map, testing::test_vocabulary());
  for (int k = 0; k <= 21; ++k) add(first, k, Sim3());  // two thirds of a turn
  {
    std::lock_guard<std::mutex> lock(map.mutex());
    map.start_new_map();
  }
  testing::GroundTruthMapper second(map, testing::test_vocabulary());
  second.know_points_of(first);
  for (int k = 26; k <= 40; ++k) add(second, k, k == 26 ? S_second_world : Sim3());  // back over the start at 32
  closer.finish();
  run.stats = closer.stats();
  std::lock_guard<std::mutex> lock(map.mutex());
  run.merges = map.merges();
  run.maps = map.map_ids();
  for (const KeyFramePtr& kf : map.keyframes()) {
    run.worst_keyframe_error_m =
        std::max(run.worst_keyframe_error_m, (kf->center() - truth.at(kf->id).translation()).norm());
    ++run.keyframes;
  }
  return run;
}

void expect_known_merge(const MergeRun& run, const Sim3& S_second_world, double scale_tolerance, const char* what) {
  ASSERT_EQ(run.merges.size(), 1u) << what;
  ASSERT_EQ(run.stats.loops.size(), 1u) << what;
  EXPECT_TRUE(run.stats.loops[0].merged) << what;
  EXPECT_EQ(run.merges[0].from, 1u) << what;
  EXPECT_EQ(run.merges[0].into, 0u) << what;
  EXPECT_EQ(run.maps, std::vector<std::uint32_t>{0}) << what;
  // The merge's similarity takes the second world back to the first: the inverse of the one applied.
  const Sim3 error = run.merges[0].S * S_second_world;
  const double angle_deg = Eigen::AngleAxisd(error.R).angle() * 180.0 / M_PI;
  EXPECT_LT(angle_deg, 0.3) << what;
  EXPECT_NEAR(error.s, 1.0, scale_tolerance) << what;
  // Its translation, measured where the map is (the cavity, 7 cm under the path).
  const Eigen::Vector3d at(0.0, 0.0, 0.0);
  EXPECT_LT((error * at - at).norm(), 0.002) << what;
  EXPECT_LT(run.worst_keyframe_error_m, 0.002) << what;
  std::printf(
      "%s merge: keyframe %llu with %llu, recovered the world to %.3f deg, %.2f mm, scale x %.4f; "
      "worst keyframe %.2f mm from the truth over %zu keyframes\n",
      what, static_cast<unsigned long long>(run.stats.loops[0].keyframe_id),
      static_cast<unsigned long long>(run.stats.loops[0].loop_keyframe_id), angle_deg, (error * at - at).norm() * 1000,
      error.s, run.worst_keyframe_error_m * 1000, run.keyframes);
}

Sim3 second_world(double scale) {
  Sim3 S;
  S.R = Eigen::AngleAxisd(25.0 * M_PI / 180.0, Eigen::Vector3d(0.3, -0.5, 1.0).normalized()).toRotationMatrix();
  S.t = Eigen::Vector3d(0.06, -0.04, 0.03);
  S.s = scale;
  return S;
}

TEST(MapMerge, RgbdMapsOfOnePlaceMergeWithTheKnownRigidTransform) {
  const Sim3 S = second_world(1.0);
  expect_known_merge(run_merge(true, S), S, 1e-12, "rgbd");
}

TEST(MapMerge, MonocularMapsOfOnePlaceMergeWithTheKnownSimilarity) {
  const Sim3 S = second_world(1.3);
  expect_known_merge(run_merge(false, S), S, 0.01, "monocular");
}

// Without a place in common the maps stay apart.
TEST(MapMerge, MapsWithoutACommonPlaceStayApart) {
  Map map;
  LoopClosingOptions lo;
  lo.fix_scale = true;
  LoopCloser closer(testing::test_vocabulary(), lo);
  const testing::LoopPath path;
  const auto camera = testing::test_camera(testing::test_renderer().camera(), 0.08);
  testing::GroundTruthMapper first(map, testing::test_vocabulary());
  std::unique_ptr<testing::GroundTruthMapper> second;
  for (int k = 0; k <= 24; ++k) {
    if (k == 12) {
      std::lock_guard<std::mutex> lock(map.mutex());
      map.start_new_map();
      second = std::make_unique<testing::GroundTruthMapper>(map, testing::test_vocabulary());
    }
    const testing::RenderedView& view = testing::render_on_path(path, 2 * M_PI * k / 32);
    SlamFrame frame = testing::make_frame(static_cast<std::uint64_t>(k), 0.1 * k, view.colour, view.depth, camera);
    closer.on_keyframe(
        (second ? *second : first)
            .add(std::move(frame), view.depth, view.T_world_camera, k == 12 ? second_world(1.0) : Sim3()),
        map);
  }
  closer.finish();
  std::lock_guard<std::mutex> lock(map.mutex());
  EXPECT_TRUE(map.merges().empty());
  EXPECT_EQ(map.map_ids(), (std::vector<std::uint32_t>{0, 1}));
  EXPECT_EQ(map.num_keyframes_in(0), 12u);
  EXPECT_EQ(map.num_keyframes_in(1), 13u);
}

TEST(LoopCloser, OptionsAreValidated) {
  LoopClosingOptions o;
  o.min_loop_matches = 10;
  EXPECT_NE(o.validate().find("min_loop_matches = 10 must be >= min_sim3_inliers (20)"), std::string::npos);
  EXPECT_THROW(LoopCloser(testing::test_vocabulary(), o), std::invalid_argument);
  o = LoopClosingOptions{};
  o.consistency = 0;
  EXPECT_NE(o.validate().find("consistency = 0"), std::string::npos);
  EXPECT_EQ(LoopClosingOptions{}.validate(), "");
}

}  // namespace
}  // namespace mspipe::slam
