// A picture of a trajectory evaluation (OpenCV drawing, no plotting library):
// left, the top view (x-y) of ground truth and the aligned estimate; right, the
// ATE error over time. Axes carry labels and tick values in metres / seconds.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "trajectory_metrics.hpp"

namespace mspipe::eval {

struct TrajectoryPlotOptions {
  int width = 1000;  ///< the two panels side by side, each width / 2 wide
  int height = 500;
  std::string title;  ///< drawn above the panels, e.g. the estimate's name
};

/// An 8-bit BGR image of `result` (needs at least one associated pair).
cv::Mat render_trajectory_plot(const TrajectoryEvaluation& result, const TrajectoryPlotOptions& options = {});

}  // namespace mspipe::eval
