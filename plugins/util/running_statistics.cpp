#include "running_statistics.hpp"

#include <algorithm>

namespace mspipe::util {

void RunningStatistics::add(double x) {
  ++n_;
  const double d = x - mean_;
  mean_ += d / static_cast<double>(n_);
  m2_ += d * (x - mean_);
  min_ = n_ == 1 ? x : std::min(min_, x);
  max_ = n_ == 1 ? x : std::max(max_, x);
}

}  // namespace mspipe::util
