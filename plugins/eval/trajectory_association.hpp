// Timestamp association of two trajectories, as the TUM RGB-D benchmark's
// associate.py / evaluate_ate.py do it.
#pragma once

#include <cstddef>
#include <vector>

#include "mspipe/payloads/pose.hpp"

namespace mspipe::eval {

/// One associated pair: indexes into the two trajectories' pose lists.
struct PosePair {
  std::size_t first = 0;
  std::size_t second = 0;
};

/// Associates `first` with `second` by timestamp, TUM's convention: every pair
/// with |t_first - t_second| < max_difference_s (strictly) is a candidate; the
/// candidates are taken greedily by smallest difference (ties by the first's,
/// then the second's timestamp), each pose used at most once; the result is
/// sorted by the first's timestamp. The inputs need not be sorted.
/// evaluate_ate.py calls this with first = ground truth, second = estimate.
std::vector<PosePair> associate(const Trajectory& first, const Trajectory& second, double max_difference_s = 0.02);

}  // namespace mspipe::eval
