// The map on a path that revisits (issue 24's soak, short): it must not grow
// with the laps, and what local mapping culls must be freed. The long run with
// memory and time figures is bench/slam_soak.cpp (docs/reliability.md).
#include <gtest/gtest.h>
#include <algorithm>

#include <map>
#include <memory>

#include "place_recognition/loop_closer.hpp"
#include "place_recognition/relocalizer.hpp"
#include "slam_test_support.hpp"

namespace mspipe::slam {
namespace {

struct LapCounts {
  std::size_t keyframes = 0, points = 0;
};

TEST(SlamSoak, MapStaysBoundedOverLapsOfTheSamePathAndCulledKeyframesAreFreed) {
  ASSERT_TRUE(testing::committed_vocabulary()) << "the committed vocabulary is missing";
  constexpr std::uint64_t kHalf = 60;  // a lap: scene frames 0-59 and back, 118 frames
  constexpr std::uint64_t kLap = 2 * (kHalf - 1);
  constexpr int kLaps = 4;
  const synthetic::SyntheticEndoscope scene(testing::static_scene_options(false));
  SlamOptions o;
  o.mode = SensorMode::kMonocular;
  o.mapping_thread = false;                             // deterministic
  SlamSystem slam(o, testing::committed_vocabulary());  // with relocalization and loop closing, as slam.orb

  std::map<std::uint64_t, std::weak_ptr<KeyFrame>> seen;  // every keyframe that was ever in the map
  std::vector<LapCounts> after_lap;
  int tracked = 0;
  for (std::uint64_t k = 0; k < kLap * kLaps; ++k) {
    synthetic::SyntheticSample s = scene.render(testing::revisiting_path_frame(k, kHalf));
    s.frame.timestamp = static_cast<double>(k) / 30.0;
    s.kinematics.timestamp = s.frame.timestamp;
    s.frame.depth = cv::Mat();
    if (slam.process(s.frame, &s.kinematics).valid) ++tracked;
    {
      std::lock_guard<std::mutex> lock(slam.map().mutex());
      for (const KeyFramePtr& kf : slam.map().keyframes()) seen.emplace(kf->id, kf);
    }
    if ((k + 1) % kLap == 0) after_lap.push_back({slam.num_keyframes(), slam.num_points()});
  }
  ASSERT_EQ(after_lap.size(), static_cast<std::size_t>(kLaps));
  EXPECT_GT(tracked, static_cast<int>(kLap * kLaps * 9 / 10));
  for (std::size_t i = 0; i < after_lap.size(); ++i)
    std::printf("after lap %zu: %zu keyframes, %zu points\n", i + 1, after_lap[i].keyframes, after_lap[i].points);
  // Laps 3 and 4 see nothing laps 1 and 2 did not. Measured 2026-12-25
  // (keyframes need the view to have moved, TrackingOptions::keyframe_min_shift_px):
  // 7, 6, 7, 8 keyframes and 774, 671, 747, 771 points after laps 1-4
  // (2026-12-24, before: 6, 7, 8, 7 and 675, 734, 786, 745). The bounds take
  // the larger of laps 1 and 2: a map that keeps one keyframe more per lap
  // fails the first, one that keeps 6 % more points per lap the second.
  const LapCounts first_two{std::max(after_lap[0].keyframes, after_lap[1].keyframes),
                            std::max(after_lap[0].points, after_lap[1].points)};
  EXPECT_LE(after_lap[3].keyframes, first_two.keyframes + 1);
  EXPECT_LE(static_cast<double>(after_lap[3].points), 1.12 * static_cast<double>(first_two.points));

  // Culled keyframes are freed: the only ones still alive outside the map are
  // those the tracker still refers to (its reference and last keyframe).
  // Before the records were rebased (Tracker::rebase_records_on_live_keyframes)
  // every frame's record kept its culled reference keyframe, images included.
  std::size_t culled = 0, culled_alive = 0;
  {
    std::lock_guard<std::mutex> lock(slam.map().mutex());
    for (const auto& [id, weak] : seen) {
      if (slam.map().keyframe(id)) continue;
      ++culled;
      if (!weak.expired()) ++culled_alive;
    }
  }
  std::printf("%zu keyframes culled, %zu of them still alive\n", culled, culled_alive);
  EXPECT_GT(culled, 0u);
  EXPECT_LE(culled_alive, 2u);
  slam.finish();
}

}  // namespace
}  // namespace mspipe::slam
