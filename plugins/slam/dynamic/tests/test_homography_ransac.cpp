#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "dynamic/homography_ransac.hpp"
#include "two_view_fixture.hpp"

namespace mspipe::slam {
namespace {

// A camera turning about its centre: x_current ~ K R K^-1 x_previous.
struct Rotation {
  CameraModel camera = testing::test_camera();
  Eigen::Matrix3d H;
  Rotation() {
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd(0.04, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(-0.02, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    H = camera.K() * R * camera.K().inverse();
    H /= H.norm();
  }
  Eigen::Vector2d transfer(const Eigen::Vector2d& p) const { return (H * p.homogeneous()).hnormalized(); }
};

struct Matches {
  std::vector<Eigen::Vector2d> previous, current;
  std::vector<bool> outlier;
};

// `n` matches of the rotation with `noise_px` noise; a fraction replaced by
// matches to random pixels (moving points, mismatches).
Matches make_matches(const Rotation& r, int n, double noise_px, double outlier_fraction, std::uint64_t seed) {
  Matches m;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p(40 + 560 * u(rng), 40 + 400 * u(rng));
    m.previous.push_back(p);
    const bool out = u(rng) < outlier_fraction;
    m.outlier.push_back(out);
    m.current.push_back(out ? Eigen::Vector2d(640 * u(rng), 480 * u(rng))
                            : r.transfer(p) + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  return m;
}

double transfer_error(const Eigen::Matrix3d& H, const Eigen::Vector2d& previous, const Eigen::Vector2d& current) {
  return ((H * previous.homogeneous()).hnormalized() - current).norm();
}

TEST(HomographyRansac, FourPointsGiveTheTrueMatrix) {
  const Rotation r;
  const std::array<Eigen::Vector2d, 4> p0 = {Eigen::Vector2d(100, 80), Eigen::Vector2d(520, 120),
                                             Eigen::Vector2d(480, 400), Eigen::Vector2d(150, 380)};
  std::array<Eigen::Vector2d, 4> p1;
  for (std::size_t i = 0; i < 4; ++i) p1[i] = r.transfer(p0[i]);
  Eigen::Matrix3d H;
  ASSERT_TRUE(four_point_homography(p0, p1, H));
  EXPECT_NEAR(H.norm(), 1.0, 1e-12);
  EXPECT_LT(std::min((H - r.H).norm(), (H + r.H).norm()), 1e-9);
}

TEST(HomographyRansac, ThreeCollinearPointsAreDegenerate) {
  const std::array<Eigen::Vector2d, 4> p0 = {Eigen::Vector2d(100, 100), Eigen::Vector2d(200, 200),
                                             Eigen::Vector2d(300, 300), Eigen::Vector2d(150, 380)};
  const std::array<Eigen::Vector2d, 4> p1 = {Eigen::Vector2d(110, 105), Eigen::Vector2d(210, 205),
                                             Eigen::Vector2d(310, 305), Eigen::Vector2d(160, 385)};
  Eigen::Matrix3d H;
  EXPECT_FALSE(four_point_homography(p0, p1, H));
}

// 40 % random matches: the estimate transfers the true points within the
// noise, nearly every far outlier is out, and the reported count is the
// exact count of matches within the threshold (abandoning losing hypotheses
// early never shortens the winner's count).
TEST(HomographyRansac, RecoversTheRotationFromContaminatedMatches) {
  const Rotation r;
  const Matches m = make_matches(r, 600, 0.3, 0.4, 2);
  HomographyRansacOptions o;
  const HomographyRansacResult h = homography_ransac(m.previous, m.current, o);
  ASSERT_TRUE(h.found);
  EXPECT_FALSE(h.from_hypothesis);
  EXPECT_GT(h.iterations, 10);
  int inliers = 0, far = 0, far_in = 0;
  for (std::size_t i = 0; i < m.previous.size(); ++i) {
    const bool in = transfer_error(h.H, m.previous[i], m.current[i]) <= o.threshold_px;
    inliers += in;
    if (m.outlier[i] && transfer_error(r.H, m.previous[i], m.current[i]) > 3.0) {
      ++far;
      far_in += in;
    }
  }
  EXPECT_EQ(inliers, h.inliers);
  ASSERT_GT(far, 200);
  EXPECT_EQ(far_in, 0);
  for (int y = 50; y < 480; y += 100)
    for (int x = 50; x < 640; x += 100) {
      const Eigen::Vector2d p(x, y);
      EXPECT_LT(transfer_error(h.H, p, r.transfer(p)), 0.3) << "at " << x << ", " << y;
    }
}

// A good hypothesis (here the truth) is scored first and kept (refined)
// unless a sample beats it; RANSAC draws no more samples than without it
// (the count follows the inlier ratio, which a sample reaches too). A useless
// one changes nothing but its own scoring; a seed gives the same answer.
TEST(HomographyRansac, AGoodHypothesisIsKept) {
  const Rotation r;
  const Matches m = make_matches(r, 600, 0.3, 0.4, 2);
  HomographyRansacOptions o;
  const HomographyRansacResult cold = homography_ransac(m.previous, m.current, o);
  const HomographyRansacResult warm = homography_ransac(m.previous, m.current, o, {r.H});
  ASSERT_TRUE(warm.found);
  EXPECT_TRUE(warm.from_hypothesis);
  EXPECT_LE(warm.iterations, cold.iterations);
  EXPECT_NEAR(warm.inliers, cold.inliers, 5);
  const HomographyRansacResult junk = homography_ransac(m.previous, m.current, o, {Eigen::Matrix3d::Ones()});
  EXPECT_EQ(junk.inliers, cold.inliers);
  EXPECT_FALSE(junk.from_hypothesis);
  const HomographyRansacResult again = homography_ransac(m.previous, m.current, o);
  EXPECT_EQ(again.iterations, cold.iterations);
  EXPECT_EQ(again.H, cold.H);
}

TEST(HomographyRansac, InputAndOptionsAreChecked) {
  HomographyRansacOptions o;
  o.threshold_px = -1;
  EXPECT_EQ(o.validate(), "threshold_px = -1 must be > 0");
  o = {};
  o.max_iterations = 0;
  EXPECT_EQ(o.validate(), "max_iterations = 0 is below the minimum 1");
  std::vector<Eigen::Vector2d> a(10, Eigen::Vector2d::Zero()), b(9, Eigen::Vector2d::Zero());
  try {
    homography_ransac(a, b, HomographyRansacOptions{});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "homography_ransac: 10 previous and 9 current pixels");
  }
  EXPECT_THROW(homography_ransac(a, a, o), std::invalid_argument);
  const std::vector<Eigen::Vector2d> few(3, Eigen::Vector2d(1, 2));
  EXPECT_FALSE(homography_ransac(few, few, HomographyRansacOptions{}).found);
}

}  // namespace
}  // namespace mspipe::slam
