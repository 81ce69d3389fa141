// The util.statistics stage's accumulator, a plain class testable without the framework.
#pragma once

#include <cstdint>

namespace mspipe::util {

/// Running count, mean, variance (Welford), min and max.
class RunningStatistics {
 public:
  void add(double x);
  std::uint64_t count() const { return n_; }
  double mean() const { return mean_; }
  double variance() const { return n_ > 1 ? m2_ / static_cast<double>(n_ - 1) : 0.0; }
  double min() const { return min_; }
  double max() const { return max_; }

 private:
  std::uint64_t n_ = 0;
  double mean_ = 0, m2_ = 0, min_ = 0, max_ = 0;
};

}  // namespace mspipe::util
