#include <gtest/gtest.h>

#include "trajectory_association.hpp"

namespace mspipe::eval {
namespace {

Trajectory at_times(const std::vector<double>& times) {
  Trajectory t;
  for (double s : times) t.poses.push_back({s, Eigen::Isometry3d::Identity()});
  return t;
}

TEST(Association, ToleranceIsStrictAndHonoured) {
  // Differences 0.0, 0.015, 0.025, 0.5 (well away from the bound's rounding).
  const Trajectory gt = at_times({1.0, 2.0, 3.0, 4.0});
  const Trajectory est = at_times({1.0, 2.015, 3.025, 4.5});
  const auto pairs = associate(gt, est, 0.02);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].first, 0u);
  EXPECT_EQ(pairs[0].second, 0u);
  EXPECT_EQ(pairs[1].first, 1u);
  EXPECT_EQ(pairs[1].second, 1u);
  EXPECT_EQ(associate(gt, est, 0.03).size(), 3u);
  EXPECT_EQ(associate(gt, est, 0.6).size(), 4u);
  // Strict: a difference equal to the tolerance is not a match.
  EXPECT_EQ(associate(at_times({0.5}), at_times({0.75}), 0.25).size(), 0u);
  EXPECT_EQ(associate(at_times({0.5}), at_times({0.75}), 0.2500001).size(), 1u);
}

TEST(Association, GreedyBySmallestDifferenceEachPoseOnce) {
  // est 1.01 is closest to gt 1.00 (0.01) and to gt 1.02 (0.01, tie: smaller
  // gt timestamp first); est 1.005 is closer to gt 1.00 (0.005) and wins it.
  const Trajectory gt = at_times({1.00, 1.02});
  const Trajectory est = at_times({1.005, 1.01});
  const auto pairs = associate(gt, est, 0.02);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].first, 0u);
  EXPECT_EQ(pairs[0].second, 0u);  // 1.00 <-> 1.005
  EXPECT_EQ(pairs[1].first, 1u);
  EXPECT_EQ(pairs[1].second, 1u);  // 1.02 <-> 1.01
  // A dense ground truth against one estimate pose: only one pair.
  EXPECT_EQ(associate(at_times({0.99, 1.0, 1.01}), at_times({1.004}), 0.02).size(), 1u);
}

TEST(Association, UnsortedInputSortedOutput) {
  const Trajectory gt = at_times({3.0, 1.0, 2.0});
  const Trajectory est = at_times({2.001, 3.002, 1.003});
  const auto pairs = associate(gt, est, 0.02);
  ASSERT_EQ(pairs.size(), 3u);
  for (std::size_t k = 1; k < pairs.size(); ++k)
    EXPECT_LT(gt.poses[pairs[k - 1].first].timestamp, gt.poses[pairs[k].first].timestamp);
  for (const auto& p : pairs) EXPECT_NEAR(gt.poses[p.first].timestamp, est.poses[p.second].timestamp, 0.005);
}

TEST(Association, EmptyInputs) {
  EXPECT_TRUE(associate(Trajectory{}, at_times({1.0})).empty());
  EXPECT_TRUE(associate(at_times({1.0}), Trajectory{}).empty());
}

}  // namespace
}  // namespace mspipe::eval
