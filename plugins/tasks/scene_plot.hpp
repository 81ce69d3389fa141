// A picture of an executed task (OpenCV drawing, no plotting library): the
// registered model (points in their Table 7.1 label colours), the SLAM map,
// the tool's path and the estimated and true targets, seen from above (x-y)
// and from the front (x-z), equal scale, axes in mm, with a legend.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace mspipe::tasks {

struct ScenePlotOptions {
  int width = 1200;  ///< the top view above the side view, the legend to their right
  int height = 1000;
  std::string title;  ///< drawn above the panels
  /// Returns a message naming the field, its value and the violated bound.
  std::string validate() const;
};

/// World frame, metres. `model_colours` (BGR) has one entry per model point, or is empty (grey).
struct ScenePlotInput {
  std::vector<Eigen::Vector3d> model;
  std::vector<cv::Vec3b> model_colours;
  std::vector<std::pair<std::string, cv::Vec3b>> model_legend;  ///< label names and colours to list
  std::vector<Eigen::Vector3d> map;
  std::vector<Eigen::Vector3d> path;  ///< tool tip positions in time order
  std::optional<Eigen::Vector3d> target_estimated, target_true;
  std::string target_name = "target";
};

/// One panel: `horizontal` and `vertical` are the world axes shown (0 x, 1 y, 2 z).
struct ScenePanel {
  cv::Rect area;
  int horizontal = 0, vertical = 1;
  double h0 = 0, h1 = 1, v0 = 0, v1 = 1;  ///< the visible ranges, metres
  cv::Point to_pixel(const Eigen::Vector3d& p) const;
};

struct ScenePlotLayout {
  ScenePanel top;   ///< x-y, seen from above
  ScenePanel side;  ///< x-z, seen from the front (from -y)
};

/// Where everything lands: both panels cover all the input points (plus a
/// margin) at one scale, the same x range in both.
ScenePlotLayout scene_plot_layout(const ScenePlotInput& input, const ScenePlotOptions& options = {});

/// An 8-bit BGR image of options.height x options.width. Throws
/// std::invalid_argument when model_colours does not match model.
cv::Mat render_scene_plot(const ScenePlotInput& input, const ScenePlotOptions& options = {});

/// The colours drawn for the map, the path and the two targets (BGR).
cv::Vec3b scene_plot_map_colour();
cv::Vec3b scene_plot_path_colour();
cv::Vec3b scene_plot_estimated_colour();
cv::Vec3b scene_plot_true_colour();

}  // namespace mspipe::tasks
