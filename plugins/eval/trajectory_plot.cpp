#include "trajectory_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace mspipe::eval {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200), kGroundTruth(60, 160, 60), kEstimate(40, 40, 220),
    kError(180, 90, 30);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.4;

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `ticks` ticks over `range`.
double tick_step(double range, int ticks) {
  if (!(range > 0.0)) return 1.0;
  const double raw = range / ticks;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * p;
}

std::string label(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(value) < 1e-12 ? 0.0 : value);
  return buf;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = kFontScale, int thickness = 1) {
  cv::putText(img, s, at, kFont, scale, kBlack, thickness, cv::LINE_AA);
}

void text_centred(cv::Mat& img, const std::string& s, cv::Point at) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, kFontScale, 1, &baseline);
  text(img, s, {at.x - size.width / 2, at.y});
}

// A plot area: data ranges mapped to a pixel rectangle, with grid, ticks and labels.
struct Axes {
  cv::Rect area;
  double x0, x1, y0, y1;

  cv::Point map(double x, double y) const {
    const double u = area.x + (x - x0) / (x1 - x0) * area.width;
    const double v = area.y + area.height - (y - y0) / (y1 - y0) * area.height;
    return {static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))};
  }

  void draw(cv::Mat& img, const std::string& x_label, const std::string& y_label) const {
    const double sx = tick_step(x1 - x0, 5), sy = tick_step(y1 - y0, 5);
    for (double x = std::ceil(x0 / sx) * sx; x <= x1 + 1e-9 * sx; x += sx) {
      const cv::Point p = map(x, y0);
      cv::line(img, {p.x, area.y}, {p.x, area.y + area.height}, kGrey, 1);
      text_centred(img, label(x, sx), {p.x, area.y + area.height + 15});
    }
    for (double y = std::ceil(y0 / sy) * sy; y <= y1 + 1e-9 * sy; y += sy) {
      const cv::Point p = map(x0, y);
      cv::line(img, {area.x, p.y}, {area.x + area.width, p.y}, kGrey, 1);
      int baseline = 0;
      const std::string s = label(y, sy);
      const cv::Size size = cv::getTextSize(s, kFont, kFontScale, 1, &baseline);
      text(img, s, {area.x - size.width - 5, p.y + 4});
    }
    cv::rectangle(img, area, kBlack, 1);
    text_centred(img, x_label, {area.x + area.width / 2, area.y + area.height + 33});
    text(img, y_label, {area.x - 55, area.y - 7});
  }
};

void legend(cv::Mat& img, cv::Point at, const std::vector<std::pair<std::string, cv::Scalar>>& entries) {
  for (const auto& [name, colour] : entries) {
    cv::line(img, {at.x, at.y - 4}, {at.x + 20, at.y - 4}, colour, 2, cv::LINE_AA);
    text(img, name, {at.x + 26, at.y});
    at.y += 16;
  }
}

void polyline(cv::Mat& img, const Axes& axes, const std::vector<cv::Point2d>& points, const cv::Scalar& colour) {
  std::vector<cv::Point> px;
  px.reserve(points.size());
  for (const auto& p : points) px.push_back(axes.map(p.x, p.y));
  cv::polylines(img, px, false, colour, 1, cv::LINE_AA);
  if (px.size() < 200)
    for (const auto& p : px) cv::circle(img, p, 2, colour, cv::FILLED, cv::LINE_AA);
}

}  // namespace

cv::Mat render_trajectory_plot(const TrajectoryEvaluation& r, const TrajectoryPlotOptions& options) {
  cv::Mat img(options.height, options.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int panel_w = options.width / 2;
  const int top = 62, bottom = 48, left = 65, right = 20;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s  alignment %s  ATE rmse %.4f m  matched %zu  scale %.4f", options.title.c_str(),
                to_string(r.alignment), r.ate.rmse, r.matched, r.scale);
  text(img, buf, {10, 20}, 0.5, 1);
  if (r.timestamps.empty()) return img;

  // Left: the top view, equal scale on both axes.
  std::vector<cv::Point2d> gt, est;
  for (const auto& p : r.matched_groundtruth.poses)
    gt.emplace_back(p.T_world_camera.translation().x(), p.T_world_camera.translation().y());
  for (const auto& p : r.aligned_estimate.poses)
    est.emplace_back(p.T_world_camera.translation().x(), p.T_world_camera.translation().y());
  double xmin = gt[0].x, xmax = gt[0].x, ymin = gt[0].y, ymax = gt[0].y;
  for (const auto* set : {&gt, &est})
    for (const auto& p : *set) {
      xmin = std::min(xmin, p.x), xmax = std::max(xmax, p.x);
      ymin = std::min(ymin, p.y), ymax = std::max(ymax, p.y);
    }
  const cv::Rect left_area(left, top, panel_w - left - right, options.height - top - bottom);
  const double span = std::max({xmax - xmin, (ymax - ymin) * left_area.width / left_area.height, 1e-3}) * 1.1;
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  const double span_y = span * left_area.height / left_area.width;
  const Axes top_view{left_area, cx - span / 2, cx + span / 2, cy - span_y / 2, cy + span_y / 2};
  top_view.draw(img, "x [m]", "y [m]");
  polyline(img, top_view, gt, kGroundTruth);
  polyline(img, top_view, est, kEstimate);
  legend(img, {left_area.x + 8, left_area.y + 16}, {{"ground truth", kGroundTruth}, {"aligned estimate", kEstimate}});
  text_centred(img, "top view (x-y)", {left_area.x + left_area.width / 2, top - 22});

  // Right: ATE error over time since the first pair.
  const double t0 = r.timestamps.front();
  std::vector<cv::Point2d> err;
  for (std::size_t k = 0; k < r.timestamps.size(); ++k) err.emplace_back(r.timestamps[k] - t0, r.ate_errors[k]);
  const double t_end = std::max(r.timestamps.back() - t0, 1e-3);
  const double e_max = std::max(r.ate.max, 1e-6) * 1.1;
  const cv::Rect right_area(panel_w + left, top, panel_w - left - right, options.height - top - bottom);
  const Axes error_axes{right_area, 0.0, t_end, 0.0, e_max};
  error_axes.draw(img, "time [s]", "ATE [m]");
  polyline(img, error_axes, err, kError);
  const cv::Point rmse_left = error_axes.map(0.0, r.ate.rmse), rmse_right = error_axes.map(t_end, r.ate.rmse);
  cv::line(img, rmse_left, rmse_right, kEstimate, 1, cv::LINE_AA);
  legend(img, {right_area.x + 8, right_area.y + 16}, {{"ATE error", kError}, {"rmse", kEstimate}});
  text_centred(img, "absolute trajectory error over time", {right_area.x + right_area.width / 2, top - 22});
  return img;
}

}  // namespace mspipe::eval
