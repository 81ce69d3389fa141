#include "trajectory_association.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

namespace mspipe::eval {

std::vector<PosePair> associate(const Trajectory& first, const Trajectory& second, double max_difference_s) {
  const auto& a = first.poses;
  const auto& b = second.poses;
  // The second's indexes in time order, for a window search per pose of the first.
  std::vector<std::size_t> order(b.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return b[x].timestamp < b[y].timestamp; });

  struct Candidate {
    double diff;
    std::size_t i, j;
  };
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double t = a[i].timestamp;
    auto it = std::lower_bound(order.begin(), order.end(), t - max_difference_s,
                               [&](std::size_t j, double value) { return b[j].timestamp < value; });
    for (; it != order.end() && b[*it].timestamp <= t + max_difference_s; ++it) {
      const double diff = std::abs(t - b[*it].timestamp);
      if (diff < max_difference_s) candidates.push_back({diff, i, *it});
    }
  }
  // Python's sort of (diff, a, b) tuples: by difference, then by the timestamps.
  std::sort(candidates.begin(), candidates.end(), [&](const Candidate& x, const Candidate& y) {
    return std::make_tuple(x.diff, a[x.i].timestamp, b[x.j].timestamp, x.i, x.j) <
           std::make_tuple(y.diff, a[y.i].timestamp, b[y.j].timestamp, y.i, y.j);
  });

  std::vector<bool> used_a(a.size(), false), used_b(b.size(), false);
  std::vector<PosePair> pairs;
  for (const Candidate& c : candidates) {
    if (used_a[c.i] || used_b[c.j]) continue;
    used_a[c.i] = used_b[c.j] = true;
    pairs.push_back({c.i, c.j});
  }
  std::sort(pairs.begin(), pairs.end(), [&](const PosePair& x, const PosePair& y) {
    return std::make_tuple(a[x.first].timestamp, b[x.second].timestamp, x.first) <
           std::make_tuple(a[y.first].timestamp, b[y.second].timestamp, y.first);
  });
  return pairs;
}

}  // namespace mspipe::eval
