#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "geometry/triangulation.hpp"
#include "slam_test_support.hpp"
#include "tracking/orb_matcher.hpp"

namespace mspipe::slam {
namespace {

// Frames of the synthetic scene with their ground-truth pose and depth.
class SyntheticFrames {
 public:
  SyntheticFrames() : scene_(testing::static_scene_options(false)), extractor_(OrbExtractorOptions{}) {
    camera_ = std::make_shared<const SlamCamera>(make_slam_camera(scene_.camera(), 0.0, 40.0));
    pyramid_ = std::make_shared<const ScalePyramid>(ScalePyramid::make(8, 1.2));
  }
  struct View {
    SlamFrame frame;
    cv::Mat depth;
  };
  View view(std::uint64_t k) const {
    const synthetic::SyntheticSample s = scene_.render(k);
    FrameImages images;
    cv::cvtColor(s.frame.image, images.grey, cv::COLOR_BGR2GRAY);
    View v{make_slam_frame(k, s.frame.timestamp, images, camera_, pyramid_, extractor_, nullptr, nullptr),
           s.frame.depth};
    v.frame.set_pose(s.groundtruth.T_world_camera.inverse());
    return v;
  }
  // World point of feature i from the rendered depth (nullopt where none).
  static std::optional<Eigen::Vector3d> point_of(const View& v, std::size_t i) {
    const cv::Point2f& p = v.frame.features.keys_un[i].pt;
    const float z = v.depth.at<float>(static_cast<int>(std::lround(p.y)), static_cast<int>(std::lround(p.x)));
    if (!(z > 0)) return std::nullopt;
    const SlamCamera& c = *v.frame.camera;
    const Eigen::Vector3d Xc((p.x - c.cx) / c.fx * z, (p.y - c.cy) / c.fy * z, z);
    return v.frame.T_wc() * Xc;
  }
  // A map point for feature i of view v, with descriptor, normal and scale range.
  static MapPointPtr point_for(const View& v, std::size_t i, const Eigen::Vector3d& X, std::uint64_t id) {
    auto p = std::make_shared<MapPoint>(id, X, nullptr, v.frame.id);
    p->descriptor = v.frame.features.descriptors.row(static_cast<int>(i)).clone();
    const Eigen::Vector3d ray = X - v.frame.center();
    p->normal = ray.normalized();
    const ScalePyramid& pyr = *v.frame.pyramid;
    p->max_distance =
        static_cast<float>(ray.norm() * pyr.scale[static_cast<std::size_t>(v.frame.features.keys_un[i].octave)]);
    p->min_distance = p->max_distance / pyr.scale.back();
    return p;
  }
  static double reprojection_px(const SlamFrame& f, const Eigen::Vector3d& X, std::size_t i) {
    const Eigen::Vector3d Xc = f.T_cw() * X;
    const SlamCamera& c = *f.camera;
    const Eigen::Vector2d uv(c.fx * Xc.x() / Xc.z() + c.cx, c.fy * Xc.y() / Xc.z() + c.cy);
    const cv::Point2f& k = f.features.keys_un[i].pt;
    return (uv - Eigen::Vector2d(k.x, k.y)).norm();
  }
  // A true match: within 3 px x the keypoint's scale of the point's projection
  // (FAST positions wander by a pixel or two, more at coarse levels).
  static bool true_match(const SlamFrame& f, const Eigen::Vector3d& X, std::size_t i) {
    return reprojection_px(f, X, i) < 3.0 * f.pyramid->scale[static_cast<std::size_t>(f.features.keys_un[i].octave)];
  }
  const synthetic::SyntheticEndoscope& scene() const { return scene_; }

 private:
  synthetic::SyntheticEndoscope scene_;
  OrbExtractor extractor_;
  std::shared_ptr<const SlamCamera> camera_;
  std::shared_ptr<const ScalePyramid> pyramid_;
};

TEST(OrbMatcher, FundamentalMatrixSatisfiesTheEpipolarConstraint) {
  Eigen::Matrix3d K;
  K << 500, 0, 320, 0, 510, 240, 0, 0, 1;
  Eigen::Isometry3d T1 = Eigen::Isometry3d::Identity(), T2 = Eigen::Isometry3d::Identity();
  T1.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T1.translation() = Eigen::Vector3d(0.1, 0.0, 0.2);
  T2.linear() = Eigen::AngleAxisd(-0.2, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  T2.translation() = Eigen::Vector3d(-0.3, 0.05, 0.1);
  const Eigen::Matrix3d F = fundamental_between(T1, T2, K);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d X(u(rng), u(rng), 4 + u(rng));
    const Eigen::Vector3d x1 = (K * (T1 * X)).eval(), x2 = (K * (T2 * X)).eval();
    const double e = (x2 / x2.z()).dot(F * (x1 / x1.z())) / (F * (x1 / x1.z())).head<2>().norm();
    EXPECT_NEAR(e, 0.0, 1e-9);  // distance to the epipolar line, px
  }
}

TEST(OrbMatcher, ThreeLargestBinsDropsSmallOnes) {
  std::vector<std::vector<int>> h(30);
  h[3].assign(50, 0);
  h[7].assign(20, 0);
  h[9].assign(4, 0);  // under 10 % of 50
  int a = 0, b = 0, c = 0;
  three_largest_bins(h, &a, &b, &c);
  EXPECT_EQ(a, 3);
  EXPECT_EQ(b, 7);
  EXPECT_EQ(c, -1);
}

TEST(OrbMatcher, ProjectionFromTheLastFrameFindsTheTrueFeatures) {
  const SyntheticFrames s;
  SyntheticFrames::View last = s.view(0), current = s.view(4);
  std::uint64_t id = 0;
  for (std::size_t i = 0; i < last.frame.size(); ++i)
    if (auto X = SyntheticFrames::point_of(last, i))
      last.frame.points[i] = SyntheticFrames::point_for(last, i, *X, id++);
  ASSERT_GT(id, 500u);
  const OrbMatcher matcher(0.9, true);
  const int n = matcher.search_by_projection(current.frame, last.frame, 15, true);
  EXPECT_GT(n, 400);
  int good = 0, total = 0;
  for (std::size_t i = 0; i < current.frame.size(); ++i) {
    if (!current.frame.points[i]) continue;
    ++total;
    if (SyntheticFrames::true_match(current.frame, current.frame.points[i]->position, i)) ++good;
  }
  EXPECT_EQ(total, n);
  // No ratio test here (ORB-SLAM): the pose optimisation rejects the rest.
  EXPECT_GT(static_cast<double>(good) / total, 0.85);
}

TEST(OrbMatcher, LocalMapProjectionMatchesPredictedPoints) {
  const SyntheticFrames s;
  const SyntheticFrames::View ref = s.view(0);
  SyntheticFrames::View current = s.view(6);
  std::vector<ProjectedPoint> projected;
  std::uint64_t id = 0;
  int outside = 0;
  for (std::size_t i = 0; i < ref.frame.size(); ++i) {
    const auto X = SyntheticFrames::point_of(ref, i);
    if (!X) continue;
    ProjectedPoint pp;
    const MapPointPtr p = SyntheticFrames::point_for(ref, i, *X, id++);
    if (!project_into_frame(current.frame, *p, 0.5f, &pp)) {
      ++outside;
      continue;
    }
    pp.point = p;
    projected.push_back(pp);
  }
  ASSERT_GT(projected.size(), 500u);
  const OrbMatcher matcher(0.8);
  const int n = matcher.search_by_projection(current.frame, projected, 1.0);
  EXPECT_GT(n, static_cast<int>(projected.size()) / 2);
  int good = 0;
  for (std::size_t i = 0; i < current.frame.size(); ++i)
    if (current.frame.points[i] && SyntheticFrames::true_match(current.frame, current.frame.points[i]->position, i))
      ++good;
  EXPECT_GT(static_cast<double>(good) / n, 0.9);
}

TEST(OrbMatcher, InitializationMatchesAgreeWithGroundTruth) {
  const SyntheticFrames s;
  const SyntheticFrames::View a = s.view(0), b = s.view(5);
  std::vector<cv::Point2f> prev;
  for (const cv::KeyPoint& k : a.frame.features.keys_un) prev.push_back(k.pt);
  std::vector<int> matches;
  const OrbMatcher matcher(0.9, true);
  const int n = matcher.search_for_initialization(a.frame, b.frame, prev, matches, 100);
  EXPECT_GT(n, 50);  // level-0 features only, as ORB-SLAM
  int good = 0, counted = 0, total = 0;
  for (std::size_t i = 0; i < matches.size(); ++i) {
    if (matches[i] < 0) continue;
    ++total;
    EXPECT_EQ(prev[i], b.frame.features.keys_un[static_cast<std::size_t>(matches[i])].pt);
    const auto X = SyntheticFrames::point_of(a, i);
    if (!X) continue;
    ++counted;
    if (SyntheticFrames::true_match(b.frame, *X, static_cast<std::size_t>(matches[i]))) ++good;
  }
  EXPECT_EQ(total, n);
  EXPECT_GT(static_cast<double>(good) / counted, 0.93);  // RANSAC removes the rest
}

// Levels 0-1 (the tracker's default): more matches, each within its level,
// as correct as level 0's.
TEST(OrbMatcher, InitializationMatchesTheFinestLevelsAsked) {
  const SyntheticFrames s;
  const SyntheticFrames::View a = s.view(0), b = s.view(5);
  std::vector<cv::Point2f> start;
  for (const cv::KeyPoint& k : a.frame.features.keys_un) start.push_back(k.pt);
  const OrbMatcher matcher(0.9, true);
  std::vector<cv::Point2f> prev0 = start, prev1 = start;
  std::vector<int> level0, levels01;
  const int n0 = matcher.search_for_initialization(a.frame, b.frame, prev0, level0, 100, 0);
  const int n1 = matcher.search_for_initialization(a.frame, b.frame, prev1, levels01, 100, 1);
  EXPECT_GT(n1, n0 + n0 / 2);
  int good = 0, counted = 0, at_level1 = 0;
  for (std::size_t i = 0; i < levels01.size(); ++i) {
    if (levels01[i] < 0) continue;
    const cv::KeyPoint& k1 = a.frame.features.keys_un[i];
    const cv::KeyPoint& k2 = b.frame.features.keys_un[static_cast<std::size_t>(levels01[i])];
    EXPECT_LE(k1.octave, 1);
    EXPECT_EQ(k1.octave, k2.octave);
    at_level1 += k1.octave == 1;
    const auto X = SyntheticFrames::point_of(a, i);
    if (!X) continue;
    ++counted;
    if (SyntheticFrames::true_match(b.frame, *X, static_cast<std::size_t>(levels01[i]))) ++good;
  }
  EXPECT_GT(at_level1, n0 / 2);
  EXPECT_GT(static_cast<double>(good) / counted, 0.93);
}

TEST(OrbMatcher, TriangulationSearchGivesPointsOnTheSurface) {
  const SyntheticFrames s;
  // About 7 mm of camera motion at 7 cm depth: 1 px of noise is about 1.5 % of depth.
  const SyntheticFrames::View a = s.view(0), b = s.view(45);
  auto vocabulary = testing::committed_vocabulary();
  ASSERT_NE(vocabulary, nullptr) << "the committed vocabulary is missing";
  auto kf1 = std::make_shared<KeyFrame>(0, a.frame);
  auto kf2 = std::make_shared<KeyFrame>(1, b.frame);
  kf1->features.compute_bow(*vocabulary);
  kf2->features.compute_bow(*vocabulary);
  const Eigen::Matrix3d K = a.frame.camera->K();
  const Eigen::Matrix3d F12 = fundamental_between(kf1->T_cw(), kf2->T_cw(), K);
  const OrbMatcher matcher(0.6, false);
  std::vector<std::pair<int, int>> pairs;
  const int n = matcher.search_for_triangulation(*kf1, *kf2, F12, pairs, false);
  EXPECT_GT(n, 100);
  int good = 0, checked = 0;
  for (const auto& [i1, i2] : pairs) {
    const cv::Point2f p1 = kf1->features.keys_un[static_cast<std::size_t>(i1)].pt;
    const cv::Point2f p2 = kf2->features.keys_un[static_cast<std::size_t>(i2)].pt;
    Eigen::Vector3d X;
    if (!triangulate_dlt(K, kf1->T_cw(), kf2->T_cw(), {p1.x, p1.y}, {p2.x, p2.y}, &X)) continue;
    const auto truth = SyntheticFrames::point_of(a, static_cast<std::size_t>(i1));
    if (!truth) continue;
    ++checked;
    const double depth = (a.frame.T_cw() * *truth).z();
    if ((X - *truth).norm() < 0.03 * depth) ++good;
  }
  ASSERT_GT(checked, 80);
  EXPECT_GT(static_cast<double>(good) / checked, 0.85);  // the mapping checks then drop the rest
}

TEST(OrbMatcher, BowSearchAndFuseFindTheSamePoints) {
  const SyntheticFrames s;
  const SyntheticFrames::View a = s.view(0);
  SyntheticFrames::View b = s.view(3);
  auto vocabulary = testing::committed_vocabulary();
  ASSERT_NE(vocabulary, nullptr) << "the committed vocabulary is missing";
  Map map;
  auto kf = std::make_shared<KeyFrame>(map.new_keyframe_id(), a.frame);
  kf->features.compute_bow(*vocabulary);
  map.add_keyframe(kf);
  for (std::size_t i = 0; i < a.frame.size(); ++i) {
    const auto X = SyntheticFrames::point_of(a, i);
    if (!X) continue;
    auto p = SyntheticFrames::point_for(a, i, *X, map.new_point_id());
    map.add_point(p);
    map.add_observation(p, kf, static_cast<int>(i));
  }
  b.frame.features.compute_bow(*vocabulary);
  std::vector<MapPointPtr> matches;
  const int n = OrbMatcher(0.7, true).search_by_bow(*kf, b.frame, matches);
  EXPECT_GT(n, 100);
  int good = 0;
  for (std::size_t i = 0; i < matches.size(); ++i)
    if (matches[i] && SyntheticFrames::true_match(b.frame, matches[i]->position, i)) ++good;
  EXPECT_GT(static_cast<double>(good) / n, 0.95);

  // A second keyframe with its own duplicate points of the same surface:
  // fusing the first keyframe's points into it merges the duplicates.
  auto kf2 = std::make_shared<KeyFrame>(map.new_keyframe_id(), b.frame);
  std::fill(kf2->points.begin(), kf2->points.end(), nullptr);
  map.add_keyframe(kf2);
  int duplicates = 0;
  for (std::size_t i = 0; i < b.frame.size(); ++i) {
    const auto X = SyntheticFrames::point_of(b, i);
    if (!X) continue;
    auto p = SyntheticFrames::point_for(b, i, *X, map.new_point_id());
    map.add_point(p);
    map.add_observation(p, kf2, static_cast<int>(i));
    ++duplicates;
  }
  const std::size_t before = map.num_points();
  const int fused = OrbMatcher().fuse(kf2, kf->live_points(), map);
  EXPECT_GT(fused, 200);
  EXPECT_LT(map.num_points(), before);  // replaced points left the map
  int shared = 0;
  for (const MapPointPtr& p : kf2->live_points())
    if (p->observed_by(kf->id)) ++shared;
  EXPECT_GT(shared, 200);
  EXPECT_GT(duplicates, 0);
}

}  // namespace
}  // namespace mspipe::slam
