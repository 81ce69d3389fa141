#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <vector>

#include "map_files/map_export.hpp"
#include "pinhole_test_camera.hpp"
#include "tracking/map.hpp"

namespace mspipe::slam {
namespace {

std::shared_ptr<const SlamCamera> test_camera() {
  return std::make_shared<const SlamCamera>(make_slam_camera(testing::pinhole_test_model(), 0.0, 40.0));
}

std::shared_ptr<const ScalePyramid> test_pyramid() {
  return std::make_shared<const ScalePyramid>(ScalePyramid::make(8, 1.2));
}

// A keyframe with n features at fixed pixels and random descriptors.
KeyFramePtr make_keyframe(Map& map, int n, const Eigen::Vector3d& centre, std::uint32_t seed, int label = -1) {
  FeatureSet f;
  if (label >= 0) f.labels.assign(static_cast<std::size_t>(n), static_cast<std::uint16_t>(label));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  f.descriptors = cv::Mat(n, 32, CV_8U);
  for (int i = 0; i < n; ++i) {
    f.keys.emplace_back(
        cv::Point2f(10.0f + 5.0f * static_cast<float>(i % 100), 10.0f + 5.0f * static_cast<float>(i / 100)), 7.0f, 0.0f,
        0.0f, i % 3);
    for (int b = 0; b < 32; ++b) f.descriptors.at<std::uint8_t>(i, b) = static_cast<std::uint8_t>(byte(rng));
  }
  f.keys_un = f.keys;
  f.right_u.assign(static_cast<std::size_t>(n), -1.0f);
  f.depth.assign(static_cast<std::size_t>(n), -1.0f);
  f.rejected.assign(static_cast<std::size_t>(n), 0);
  auto cam = test_camera();
  f.grid.build(f.keys_un, *cam);
  Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
  T_wc.translation() = centre;
  auto kf = std::make_shared<KeyFrame>(map.new_keyframe_id(), 0, 0.0, cam, test_pyramid(), f, T_wc.inverse());
  map.add_keyframe(kf);
  return kf;
}

MapPointPtr make_point(Map& map, const Eigen::Vector3d& p, const KeyFramePtr& ref) {
  auto mp = std::make_shared<MapPoint>(map.new_point_id(), p, ref, 0);
  map.add_point(mp);
  return mp;
}

// Three keyframes: A and B share 20 points, B and C 16, A and C 5; A is the origin.
struct SmallMap {
  Map map;
  KeyFramePtr a, b, c;
  std::vector<MapPointPtr> ab, bc, ac;
  SmallMap() {
    a = make_keyframe(map, 60, {0, 0, 0}, 1);
    b = make_keyframe(map, 60, {0.1, 0, 0}, 2);
    c = make_keyframe(map, 60, {0.2, 0, 0}, 3);
    a->origin = true;
    for (int i = 0; i < 20; ++i) {
      ab.push_back(make_point(map, {0.01 * i, 0.0, 1.0}, a));
      map.add_observation(ab.back(), a, i);
      map.add_observation(ab.back(), b, i);
    }
    for (int i = 0; i < 16; ++i) {
      bc.push_back(make_point(map, {0.01 * i, 0.1, 1.0}, b));
      map.add_observation(bc.back(), b, 20 + i);
      map.add_observation(bc.back(), c, i);
    }
    for (int i = 0; i < 5; ++i) {
      ac.push_back(make_point(map, {0.01 * i, 0.2, 1.0}, a));
      map.add_observation(ac.back(), a, 40 + i);
      map.add_observation(ac.back(), c, 40 + i);
    }
    a->update_connections();
    b->update_connections();
    c->update_connections();
  }
};

TEST(Map, CovisibilityWeightsAndSpanningTree) {
  SmallMap m;
  EXPECT_EQ(m.a->weight(m.b->id), 20);
  EXPECT_EQ(m.b->weight(m.a->id), 20);
  EXPECT_EQ(m.b->weight(m.c->id), 16);
  EXPECT_EQ(m.a->weight(m.c->id), 0);  // 5 shared points: below the edge threshold of 15
  ASSERT_EQ(m.b->covisibles().size(), 2u);
  EXPECT_EQ(m.b->covisibles()[0], m.a);  // heaviest first
  EXPECT_EQ(m.b->covisibles_with_weight(18).size(), 1u);
  EXPECT_EQ(m.a->parent(), nullptr);  // origin
  EXPECT_EQ(m.b->parent(), m.a);
  EXPECT_EQ(m.c->parent(), m.b);
  EXPECT_EQ(m.a->children().count(m.b->id), 1u);
  EXPECT_EQ(m.ab[0]->num_observations(), 2);
  EXPECT_EQ(m.ab[0]->index_in(m.b->id), 0);
  EXPECT_EQ(m.b->tracked_points(2), 36);
}

TEST(Map, CullingAKeyframeReparentsItsChildrenAndKeepsItsRelativePose) {
  SmallMap m;
  const Eigen::Isometry3d T_cb = m.b->T_cw() * m.a->T_wc();
  ASSERT_TRUE(m.map.erase_keyframe(m.b));
  EXPECT_TRUE(m.b->bad());
  EXPECT_EQ(m.map.num_keyframes(), 2u);
  EXPECT_EQ(m.map.keyframe(m.b->id), nullptr);
  // C has no covisibility edge left (A shares only 5 points with it): it takes
  // B's parent.
  EXPECT_EQ(m.c->parent(), m.a);
  EXPECT_EQ(m.a->children().count(m.c->id), 1u);
  EXPECT_EQ(m.a->children().count(m.b->id), 0u);
  EXPECT_TRUE(m.b->T_c_parent.isApprox(T_cb));
  // Points seen only by A and B (two observations) lost B and were erased.
  for (const MapPointPtr& p : m.ab) EXPECT_TRUE(p->bad());
  for (const MapPointPtr& p : m.bc) EXPECT_TRUE(p->bad());
  for (const MapPointPtr& p : m.ac) EXPECT_FALSE(p->bad());
  EXPECT_EQ(m.map.num_points(), 5u);
  EXPECT_EQ(m.a->weight(m.b->id), 0);
  // The origin is never culled.
  EXPECT_FALSE(m.map.erase_keyframe(m.a));
}

TEST(Map, ReplacingAPointMovesItsObservations) {
  SmallMap m;
  const MapPointPtr keep = m.ac[0], old = m.bc[0];  // keep: A,C ; old: B,C (C sees both)
  m.map.replace_point(old, keep);
  EXPECT_TRUE(old->bad());
  EXPECT_EQ(old->replaced_by, keep);
  EXPECT_TRUE(keep->observed_by(m.b->id));
  EXPECT_EQ(keep->num_observations(), 3);
  EXPECT_EQ(m.b->points[20], keep);
  // C already observed `keep` through another feature: its slot of `old` is emptied.
  EXPECT_EQ(m.c->points[0], nullptr);
  EXPECT_EQ(m.c->points[40], keep);
}

TEST(Map, ErasingAnObservationErasesPointsLeftWithTwoOrFewer) {
  SmallMap m;
  auto d = make_keyframe(m.map, 60, {0.3, 0, 0}, 4);
  const MapPointPtr p = m.ab[3];
  m.map.add_observation(p, m.c, 55);
  m.map.add_observation(p, d, 55);
  ASSERT_EQ(p->num_observations(), 4);
  m.map.erase_observation(p, *m.c);
  EXPECT_FALSE(p->bad());
  EXPECT_EQ(m.c->points[55], nullptr);
  EXPECT_EQ(p->num_observations(), 3);
  m.map.erase_observation(p, *m.a);  // two left: erased (ORB-SLAM)
  EXPECT_TRUE(p->bad());
  EXPECT_EQ(m.b->points[3], nullptr);
  EXPECT_EQ(d->points[55], nullptr);
  EXPECT_EQ(m.map.num_points(), 40u);
}

TEST(Map, TransformAppliesASimilarityToPointsAndPoses) {
  SmallMap m;
  Sim3 S;
  S.s = 2.5;
  S.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  S.t = Eigen::Vector3d(0.1, -0.2, 0.3);
  const Eigen::Vector3d p0 = m.ab[5]->position, c0 = m.c->center();
  const Eigen::Vector3d pc0 = m.c->T_cw() * p0;  // the point in camera C
  m.map.transform(S);
  EXPECT_TRUE(m.ab[5]->position.isApprox(S * p0));
  EXPECT_TRUE(m.c->center().isApprox(S * c0));
  // Seen from the camera, the point only scales.
  EXPECT_TRUE((m.c->T_cw() * m.ab[5]->position).isApprox(S.s * pc0, 1e-9));
  EXPECT_EQ(m.map.change_index(), 1u);
}

TEST(Map, ClearFreesEverythingNobodyElseHolds) {
  std::weak_ptr<KeyFrame> wa, wb;
  std::weak_ptr<MapPoint> wp;
  {
    SmallMap m;
    wa = m.a;
    wb = m.b;
    wp = m.ab[0];
    m.map.clear();
    EXPECT_EQ(m.map.num_keyframes(), 0u);
    EXPECT_EQ(m.map.num_points(), 0u);
  }
  // The reference cycles (points <-> keyframes, covisibility, tree) are broken.
  EXPECT_TRUE(wa.expired());
  EXPECT_TRUE(wb.expired());
  EXPECT_TRUE(wp.expired());
}

TEST(Map, PointDescriptorIsTheMostCentralObservation) {
  Map map;
  auto a = make_keyframe(map, 5, {0, 0, 0}, 1), b = make_keyframe(map, 5, {0.1, 0, 0}, 2),
       c = make_keyframe(map, 5, {0.2, 0, 0}, 3);
  // Three descriptors: b's and c's differ from a's by 8 and 9 bits, from each other by 17.
  b->features.descriptors.row(0).copyTo(a->features.descriptors.row(0));
  a->features.descriptors.row(0).copyTo(c->features.descriptors.row(0));
  b->features.descriptors.at<std::uint8_t>(0, 0) ^= 0xFF;
  c->features.descriptors.at<std::uint8_t>(0, 1) ^= 0xFF;
  c->features.descriptors.at<std::uint8_t>(0, 2) ^= 0x01;
  auto p = make_point(map, {0, 0, 1}, a);
  map.add_observation(p, a, 0);
  map.add_observation(p, b, 0);
  map.add_observation(p, c, 0);
  p->update_descriptor();
  EXPECT_EQ(descriptor_distance(p->descriptor, a->features.descriptors.row(0)), 0);
  p->update_normal_and_depth(*a->pyramid);
  EXPECT_NEAR(p->normal.norm(), 1.0, 1e-12);
  EXPECT_GT(p->normal.z(), 0.9);
  // Reference keyframe a at distance 1, level 0: max = 1, min = 1 / 1.2^7.
  EXPECT_NEAR(p->max_distance, 1.0f, 1e-6);
  EXPECT_NEAR(p->min_distance, 1.0f / std::pow(1.2f, 7.0f), 1e-6);
  EXPECT_EQ(p->predict_level(0.5, *a->pyramid), 4);  // ceil(log(2) / log(1.2)) = 4
}

TEST(SemanticMap, APointTakesTheLabelItsObservationsSeeMostOften) {
  Map map;
  const KeyFramePtr a = make_keyframe(map, 10, Eigen::Vector3d::Zero(), 1, 9);  // bladder
  const KeyFramePtr b = make_keyframe(map, 10, Eigen::Vector3d(0.01, 0, 0), 2, 9);
  const KeyFramePtr c = make_keyframe(map, 10, Eigen::Vector3d(0.02, 0, 0), 3, 5);  // fat
  const KeyFramePtr unlabelled = make_keyframe(map, 10, Eigen::Vector3d(0.03, 0, 0), 4);
  const MapPointPtr p = make_point(map, Eigen::Vector3d(0, 0, 0.1), a);
  map.add_observation(p, a, 0);
  map.add_observation(p, b, 0);
  map.add_observation(p, c, 0);
  map.add_observation(p, unlabelled, 0);
  EXPECT_EQ(p->label(), 9);
  const MapPointPtr q = make_point(map, Eigen::Vector3d(0, 0, 0.1), unlabelled);
  map.add_observation(q, unlabelled, 1);
  EXPECT_EQ(q->label(), -1) << "no labelled observation";
  const MapPointPtr tie = make_point(map, Eigen::Vector3d(0, 0, 0.1), a);
  map.add_observation(tie, a, 2);
  map.add_observation(tie, c, 2);
  EXPECT_EQ(tie->label(), 5) << "a tie goes to the smaller id";
}

TEST(SemanticMap, PlyHasTheLabelledPointsInTable71Colours) {
  std::vector<ExportedPoint> points(3);
  points[0].label = 9;   // bladder: magenta
  points[1].label = 11;  // prostate: brown
  points[2].label = -1;  // unlabelled: left out
  points[1].position = Eigen::Vector3d(0.5, -0.25, 2.0);
  const std::string path = ::testing::TempDir() + "/semantic_map_test.ply";
  EXPECT_EQ(write_semantic_map_ply(path, points), 2u);
  std::ifstream in(path, std::ios::binary);
  std::stringstream all;
  all << in.rdbuf();
  const std::string text = all.str();
  const std::size_t end = text.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = text.substr(0, end);
  EXPECT_NE(header.find("element vertex 2\n"), std::string::npos) << header;
  EXPECT_NE(header.find("property ushort label\n"), std::string::npos) << header;
  const std::string body = text.substr(end + 11);
  constexpr std::size_t kRecord = 6 * 4 + 3 + 2;
  ASSERT_EQ(body.size(), 2 * kRecord);
  const auto byte = [&](std::size_t i) { return static_cast<unsigned>(static_cast<unsigned char>(body[i])); };
  EXPECT_EQ(byte(24), 255u);  // magenta: red 255, green 0, blue 255
  EXPECT_EQ(byte(25), 0u);
  EXPECT_EQ(byte(26), 255u);
  EXPECT_EQ(byte(27) | (byte(28) << 8), 9u);
  EXPECT_EQ(byte(kRecord + 24), 139u);  // brown: 139 69 19
  EXPECT_EQ(byte(kRecord + 25), 69u);
  EXPECT_EQ(byte(kRecord + 26), 19u);
  EXPECT_EQ(byte(kRecord + 27) | (byte(kRecord + 28) << 8), 11u);
  float x = 0;
  std::memcpy(&x, body.data() + kRecord, 4);
  EXPECT_FLOAT_EQ(x, 0.5f);
}

}  // namespace
}  // namespace mspipe::slam
