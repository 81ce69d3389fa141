// How well a tracked object follows its ground truth: per-sample 3-D and
// pixel errors and their summary, for evaluating the perception that feeds
// the observers (e.g. the catheter's template tracking against the synthetic
// scene's catheter).
#pragma once

#include <limits>
#include <vector>

#include "mspipe/payloads/tracked_object.hpp"

namespace mspipe::tasks {

struct ObjectErrorSample {
  double time = 0.0;
  bool tracked = false;                                           ///< the estimate was valid
  double error = std::numeric_limits<double>::quiet_NaN();        ///< m, |estimate - truth| (NaN when not tracked)
  double pixel_error = std::numeric_limits<double>::quiet_NaN();  ///< px between the pixels, when both are known
};

struct ObjectErrorSummary {
  int samples = 0;
  int tracked = 0;
  double tracked_fraction = 0.0;
  /// Over the tracked samples, m; NaN when there are none.
  double median = std::numeric_limits<double>::quiet_NaN();
  double mean = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
  /// Over the samples with both pixels, px; NaN when there are none.
  double pixel_median = std::numeric_limits<double>::quiet_NaN();
  double pixel_max = std::numeric_limits<double>::quiet_NaN();
};

/// One sample. Both must be in the same frame (std::invalid_argument
/// otherwise, naming both); an invalid truth counts as not comparable (not tracked).
ObjectErrorSample object_error(const TrackedObject& estimate, const TrackedObject& truth);

ObjectErrorSummary summarise(const std::vector<ObjectErrorSample>& samples);

}  // namespace mspipe::tasks
