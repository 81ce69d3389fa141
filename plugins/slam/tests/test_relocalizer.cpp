// Relocalisation against maps built from ground truth along the loop path:
// frames from other times (between the keyframes, higher, turned) must be
// placed within millimetres; frames of places the map has never seen must not.
#include <gtest/gtest.h>

#include <cmath>

#include "path_scene.hpp"
#include "place_recognition/place_recognition.hpp"
#include "place_recognition/relocalizer.hpp"

namespace mspipe::slam {
namespace {

using testing::LoopMapOptions;

struct PoseError {
  double translation_m, rotation_deg;
};

PoseError pose_error(const Eigen::Isometry3d& T_cw_estimate, const Eigen::Isometry3d& T_world_camera_true) {
  const Eigen::Isometry3d E = T_cw_estimate * T_world_camera_true;  // identity when exact
  return {(T_cw_estimate.inverse().translation() - T_world_camera_true.translation()).norm(),
          Eigen::AngleAxisd(E.linear()).angle() * 180.0 / M_PI};
}

class RelocalizerTest : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    LoopMapOptions o;
    o.rgbd = GetParam();
    mapper_ = std::make_unique<testing::GroundTruthMapper>(map_, testing::test_vocabulary());
    keyframes_ = testing::build_loop_map(*mapper_, o);
    camera_ = testing::test_camera(testing::test_renderer().camera(), o.rgbd ? 0.08 : 0.0);
  }
  Map map_;
  std::unique_ptr<testing::GroundTruthMapper> mapper_;
  std::vector<KeyFramePtr> keyframes_;
  std::shared_ptr<const SlamCamera> camera_;
};

// Eight views around the loop, each half-way between two keyframes, 4 mm
// higher and turned by 10 degrees: every one is relocalised within a few mm.
TEST_P(RelocalizerTest, PlacesFramesFromAnotherTimeWithinMillimetres) {
  const testing::LoopPath path;
  BowRelocalizer relocalizer(testing::test_vocabulary());
  double worst_t = 0, worst_r = 0;
  for (int i = 0; i < 8; ++i) {
    const double theta = 2 * M_PI * (4 * i + 1.5) / 32;
    const testing::RenderedView& view = testing::render_on_path(path, theta, 0.004, 10.0);
    SlamFrame frame = testing::make_frame(1000 + static_cast<std::uint64_t>(i), 0.0, view.colour,
                                          GetParam() ? view.depth : cv::Mat(), camera_);
    std::lock_guard<std::mutex> lock(map_.mutex());
    ASSERT_TRUE(relocalizer.relocalize(frame, map_)) << "view " << i << " at theta " << theta;
    ASSERT_TRUE(frame.has_pose());
    ASSERT_TRUE(frame.reference);
    // The reference keyframe is one of the two it lies between, or a neighbour of theirs.
    const auto nearest = static_cast<std::uint64_t>(std::lround((4 * i + 1.5)));
    EXPECT_LE(std::abs(static_cast<double>(frame.reference->id) - static_cast<double>(nearest)), 3.0);
    int matched = 0;
    for (std::size_t k = 0; k < frame.points.size(); ++k) {
      if (!frame.points[k]) continue;
      ++matched;
      EXPECT_FALSE(frame.outliers[k]);
    }
    EXPECT_GE(matched, 50);
    const PoseError e = pose_error(frame.T_cw(), view.T_world_camera);
    worst_t = std::max(worst_t, e.translation_m);
    worst_r = std::max(worst_r, e.rotation_deg);
  }
  EXPECT_LT(worst_t, 0.002) << "worst position error " << worst_t << " m";
  EXPECT_LT(worst_r, 0.5) << "worst rotation error " << worst_r << " deg";
  RecordProperty("worst_translation_mm", std::to_string(worst_t * 1000));
  RecordProperty("worst_rotation_deg", std::to_string(worst_r));
  const RelocalizationStats s = relocalizer.stats();
  EXPECT_EQ(s.attempts, 8u);
  EXPECT_EQ(s.successes, 8u);
  EXPECT_GE(s.last_inliers, 50);
}

// A texture the map has never seen (the same anatomy, another tissue
// pattern) must not be placed anywhere; the frame keeps no matches.
TEST_P(RelocalizerTest, RefusesAPlaceTheMapHasNotSeen) {
  const testing::PathRenderer other(11);
  const testing::LoopPath path;
  cv::Mat colour, depth;
  other.render(path.pose(1.0), &colour, &depth);
  SlamFrame frame = testing::make_frame(2000, 0.0, colour, GetParam() ? depth : cv::Mat(), camera_);
  BowRelocalizer relocalizer(testing::test_vocabulary());
  std::lock_guard<std::mutex> lock(map_.mutex());
  EXPECT_FALSE(relocalizer.relocalize(frame, map_));
  EXPECT_FALSE(frame.has_pose());
  EXPECT_EQ(frame.num_matched(), 0);
  EXPECT_EQ(relocalizer.stats().successes, 0u);
}

// Deterministic: the same frame gives the same pose bit for bit.
TEST_P(RelocalizerTest, IsDeterministic) {
  const testing::RenderedView& view = testing::render_on_path(testing::LoopPath(), 2.0, 0.002, 5.0);
  BowRelocalizer relocalizer(testing::test_vocabulary());
  Eigen::Isometry3d first;
  for (int run = 0; run < 2; ++run) {
    SlamFrame frame = testing::make_frame(3000, 0.0, view.colour, GetParam() ? view.depth : cv::Mat(), camera_);
    std::lock_guard<std::mutex> lock(map_.mutex());
    ASSERT_TRUE(relocalizer.relocalize(frame, map_));
    if (run == 0)
      first = frame.T_cw();
    else
      EXPECT_TRUE(first.matrix() == frame.T_cw().matrix());
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, RelocalizerTest, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& i) { return i.param ? "Rgbd" : "Monocular"; });

TEST(PlaceRecognition, CandidatesOfAKnownPlaceComeFirstAndLoopsExcludeCovisibles) {
  Map map;
  testing::GroundTruthMapper mapper(map, testing::test_vocabulary());
  LoopMapOptions o;
  o.turns = 0.75;  // an open path: no place is visited twice
  const std::vector<KeyFramePtr> kfs = testing::build_loop_map(mapper, o);
  std::lock_guard<std::mutex> lock(map.mutex());
  // A keyframe's own vector: it (or its group) ranks first.
  const KeyFramePtr& query = kfs[10];
  const std::vector<KeyFramePtr> reloc = relocalization_candidates(query->features.bow, map);
  ASSERT_FALSE(reloc.empty());
  EXPECT_LE(std::abs(static_cast<double>(reloc.front()->id) - static_cast<double>(query->id)), 2.0);
  // As a loop query it must not find itself or any covisible keyframe.
  const double min_score = lowest_covisible_score(*query);
  EXPECT_GT(min_score, 0.0);
  EXPECT_LT(min_score, 1.0);
  for (const KeyFramePtr& c : loop_candidates(*query, min_score, map)) {
    EXPECT_NE(c->id, query->id);
    EXPECT_EQ(query->connections().count(c->id), 0u) << "candidate " << c->id << " is covisible";
  }
  EXPECT_TRUE(loop_candidates(*query, 1.01, map).empty());

  PlaceQueryOptions bad;
  bad.min_common_words_ratio = 0;
  EXPECT_NE(bad.validate().find("min_common_words_ratio = 0"), std::string::npos);
}

TEST(Relocalizer, OptionsAreValidated) {
  RelocalizationOptions o;
  o.min_inliers = 5;
  EXPECT_NE(o.validate().find("min_inliers = 5 must be >= min_pnp_inliers (10)"), std::string::npos);
  EXPECT_THROW(BowRelocalizer(testing::test_vocabulary(), o), std::invalid_argument);
  EXPECT_EQ(RelocalizationOptions{}.validate(), "");
}

}  // namespace
}  // namespace mspipe::slam
