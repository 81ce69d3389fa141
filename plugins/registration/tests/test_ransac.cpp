// RANSAC over putative correspondences against known transforms.
#include <gtest/gtest.h>

#include <random>

#include "correspondence_ransac.hpp"
#include "registration_metrics.hpp"

namespace mspipe::registration {
namespace {

struct Problem {
  std::vector<Eigen::Vector3f> src, src_n, tgt, tgt_n;
  std::vector<PointMatch> matches;
  Eigen::Isometry3d T;
};

// `n` points in a 100 mm box with random normals, moved by a known T with
// 0.1 mm noise; `inlier_share` of the matches are true, the rest random.
Problem make_problem(int n, double inlier_share, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> box(-50, 50);
  std::normal_distribution<float> g(0, 1);
  Problem p;
  p.T = Eigen::Isometry3d::Identity();
  p.T.linear() = Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  p.T.translation() = Eigen::Vector3d(30, -12, 44);
  const Eigen::Isometry3f Tf = p.T.cast<float>();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f s(box(rng), box(rng), box(rng));
    const Eigen::Vector3f sn = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    p.src.push_back(s);
    p.src_n.push_back(sn);
    p.tgt.push_back(Tf * s + 0.1f * Eigen::Vector3f(g(rng), g(rng), g(rng)));
    p.tgt_n.push_back(Tf.linear() * sn);
  }
  std::uniform_int_distribution<int> any(0, n - 1);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < n; ++i)
    p.matches.push_back({i, u(rng) < inlier_share ? i : any(rng), static_cast<float>(u(rng))});
  return p;
}

TEST(Ransac, RecoversTheTransformAmongManyOutliers) {
  const Problem p = make_problem(2000, 0.1, 3);
  RansacOptions o;
  o.inlier_distance = 1.0;
  o.min_edge = 5.0;
  const RansacResult r = ransac_rigid(p.src, p.src_n, p.tgt, p.tgt_n, p.matches, o);
  ASSERT_FALSE(r.hypotheses.empty());
  const RigidHypothesis& best = r.hypotheses.front();
  EXPECT_LT(rotation_error_deg(best.T_target_source, p.T), 0.05);
  EXPECT_LT(translation_error(best.T_target_source, p.T), 0.05);
  EXPECT_GT(best.inliers, 150);  // ~200 true matches, a few lost to the one-to-one count
  EXPECT_LT(best.inliers, 260);
  EXPECT_EQ(static_cast<std::size_t>(best.inliers), best.inlier_matches.size());
  EXPECT_LT(r.iterations, o.max_iterations);  // the confidence ended it
  EXPECT_GT(r.scored, 0);
}

TEST(Ransac, DeterministicForASeedAndHypothesesAreDistinct) {
  const Problem p = make_problem(800, 0.15, 4);
  RansacOptions o;
  o.inlier_distance = 1.0;
  o.hypotheses = 4;
  const RansacResult a = ransac_rigid(p.src, p.src_n, p.tgt, p.tgt_n, p.matches, o);
  const RansacResult b = ransac_rigid(p.src, p.src_n, p.tgt, p.tgt_n, p.matches, o);
  ASSERT_EQ(a.hypotheses.size(), b.hypotheses.size());
  for (std::size_t i = 0; i < a.hypotheses.size(); ++i) {
    EXPECT_TRUE(a.hypotheses[i].T_target_source.isApprox(b.hypotheses[i].T_target_source, 0));
    if (i > 0) {
      EXPECT_LE(a.hypotheses[i].inliers, a.hypotheses[i - 1].inliers);
      EXPECT_GT(rotation_error_deg(a.hypotheses[i].T_target_source, a.hypotheses[0].T_target_source) +
                    translation_error(a.hypotheses[i].T_target_source, a.hypotheses[0].T_target_source),
                1.0);
    }
  }
}

TEST(Ransac, NormalsRejectWrongSamples) {
  // With every source normal flipped, no sample can agree: no hypothesis at all.
  Problem p = make_problem(500, 0.5, 5);
  for (auto& n : p.src_n) n = -n;
  RansacOptions o;
  o.inlier_distance = 1.0;
  o.max_iterations = 20000;
  EXPECT_TRUE(ransac_rigid(p.src, p.src_n, p.tgt, p.tgt_n, p.matches, o).hypotheses.empty());
  o.normal_max_angle_deg = 0;  // normals ignored
  EXPECT_FALSE(ransac_rigid(p.src, p.src_n, p.tgt, p.tgt_n, p.matches, o).hypotheses.empty());
}

TEST(Ransac, ValidationNamesTheFieldAndBadIndicesThrow) {
  RansacOptions o;
  const auto problem = o.validate();
  ASSERT_NE(problem, "");
  EXPECT_NE(problem.find("inlier_distance"), std::string::npos);
  o.inlier_distance = 1;
  EXPECT_EQ(o.validate(), "");
  o.edge_similarity = 1.5;
  EXPECT_NE(o.validate().find("edge_similarity = 1.5"), std::string::npos);
  o.edge_similarity = 0.9;
  const std::vector<Eigen::Vector3f> pts(3, Eigen::Vector3f::Zero());
  EXPECT_THROW(ransac_rigid(pts, {}, pts, {}, {{0, 0, 0}, {1, 1, 0}, {2, 7, 0}}, o), std::invalid_argument);
  EXPECT_TRUE(ransac_rigid(pts, {}, pts, {}, {{0, 0, 0}}, o).hypotheses.empty());  // fewer than 3 matches
}

}  // namespace
}  // namespace mspipe::registration
