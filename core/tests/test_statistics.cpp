#include <gtest/gtest.h>

#include <stdexcept>

#include "mspipe/statistics.hpp"

using mspipe::percentile;

TEST(Percentile, InterpolatesBetweenTheNearestRanks) {
  EXPECT_DOUBLE_EQ(percentile({4, 1, 3, 2}, 0.5), 2.5);  // order does not matter
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4, 5}, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4, 5}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4, 5}, 1.0), 5.0);
  // 0.95 of 0..100: rank 95 exactly; of 0..10: between 9 and 10.
  std::vector<double> hundred;
  for (int i = 0; i <= 100; ++i) hundred.push_back(i);
  EXPECT_DOUBLE_EQ(percentile(hundred, 0.95), 95.0);
  EXPECT_NEAR(percentile({0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, 0.95), 9.5, 1e-12);
  EXPECT_DOUBLE_EQ(percentile({7}, 0.95), 7.0);
}

TEST(Percentile, NothingOrAQuantileOutsideZeroToOneIsRefused) {
  EXPECT_THROW(percentile({}, 0.5), std::invalid_argument);
  EXPECT_THROW(percentile({1, 2}, 1.5), std::invalid_argument);
  EXPECT_THROW(percentile({1, 2}, -0.1), std::invalid_argument);
}
