#include <gtest/gtest.h>

#include <vector>

#include "running_statistics.hpp"

using mspipe::util::RunningStatistics;

TEST(RunningStatistics, KnownMeanVarianceMinAndMax) {
  RunningStatistics s;
  EXPECT_EQ(s.count(), 0u);
  for (double x : {2, 4, 4, 4, 5, 5, 7, 9}) s.add(x);
  EXPECT_EQ(s.count(), 8u);
  EXPECT_DOUBLE_EQ(s.mean(), 5.0);
  EXPECT_DOUBLE_EQ(s.variance(), 32.0 / 7.0);  // the sample variance (n - 1)
  EXPECT_EQ(s.min(), 2.0);
  EXPECT_EQ(s.max(), 9.0);
}

TEST(RunningStatistics, OneValueHasNoSpreadAndNegativeValuesKeepTheirExtremes) {
  RunningStatistics one;
  one.add(-3.25);
  EXPECT_EQ(one.variance(), 0.0);
  EXPECT_EQ(one.min(), -3.25);
  EXPECT_EQ(one.max(), -3.25);
  RunningStatistics negative;
  for (double x : {-1.0, -5.0, -2.0}) negative.add(x);
  EXPECT_EQ(negative.min(), -5.0);
  EXPECT_EQ(negative.max(), -1.0);  // not the 0 it starts from
}

TEST(RunningStatistics, StaysExactFarFromZero) {
  // Welford's update: values of 1e9 + small offsets keep their variance,
  // which the sum-of-squares formula loses to cancellation.
  RunningStatistics s;
  const std::vector<double> offsets = {4, 7, 13, 16};
  for (double d : offsets) s.add(1e9 + d);
  EXPECT_DOUBLE_EQ(s.mean(), 1e9 + 10);
  EXPECT_NEAR(s.variance(), 30.0, 1e-6);
}
