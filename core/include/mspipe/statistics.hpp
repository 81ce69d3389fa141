// Order statistics shared by the runner's timings, the stages' metrics and
// the benchmarks, so that a "p95" means the same everywhere.
#pragma once

#include <vector>

#include "mspipe/export.hpp"

namespace mspipe {

/// The q-quantile (0 <= q <= 1) of `values`, interpolated linearly between
/// the two nearest ranks (NumPy's default): 0.5 of {1, 2, 3, 4} is 2.5.
/// Throws std::invalid_argument on an empty list or a q outside [0, 1]: a
/// median of nothing is no number (callers leave the metric out instead).
MSPIPE_API double percentile(std::vector<double> values, double q);

}  // namespace mspipe
