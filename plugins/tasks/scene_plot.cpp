#include "scene_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace mspipe::tasks {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225);
const cv::Vec3b kMap(0, 0, 0), kPath(230, 120, 0), kEstimated(0, 0, 230), kTrue(0, 170, 0), kModelGrey(170, 170, 170);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.45;
// Pixels around the plot areas: title and panel titles, tick labels, the legend column.
constexpr int kTop = 50, kGap = 75, kBottom = 55, kLeft = 75, kRight = 20, kLegend = 230;

cv::Scalar scalar(const cv::Vec3b& c) { return {double(c[0]), double(c[1]), double(c[2])}; }

// A "nice" tick step (1, 2 or 5 times a power of ten) for about `ticks` ticks over `range`.
double tick_step(double range, int ticks) {
  const double raw = range / ticks;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * p;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = kFontScale) {
  cv::putText(img, s, at, kFont, scale, kBlack, 1, cv::LINE_AA);
}

void text_centred(cv::Mat& img, const std::string& s, cv::Point at, double scale = kFontScale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &baseline);
  text(img, s, {at.x - size.width / 2, at.y}, scale);
}

std::string mm_label(double metres) {
  char buf[32];
  const double v = metres * 1e3;
  std::snprintf(buf, sizeof buf, "%.0f", std::abs(v) < 0.5 ? 0.0 : v);
  return buf;
}

const char* axis_name(int axis) { return axis == 0 ? "x [mm]" : axis == 1 ? "y [mm]" : "z [mm]"; }

void draw_axes(cv::Mat& img, const ScenePanel& p, const std::string& title) {
  const double sh = tick_step((p.h1 - p.h0) * 1e3, 8) * 1e-3, sv = tick_step((p.v1 - p.v0) * 1e3, 6) * 1e-3;
  Eigen::Vector3d q = Eigen::Vector3d::Zero();
  for (double h = std::ceil(p.h0 / sh) * sh; h <= p.h1 + 1e-9; h += sh) {
    q[p.horizontal] = h;
    q[p.vertical] = p.v0;
    const int x = p.to_pixel(q).x;
    cv::line(img, {x, p.area.y}, {x, p.area.y + p.area.height}, kGrid, 1);
    text_centred(img, mm_label(h), {x, p.area.y + p.area.height + 17});
  }
  for (double v = std::ceil(p.v0 / sv) * sv; v <= p.v1 + 1e-9; v += sv) {
    q[p.horizontal] = p.h0;
    q[p.vertical] = v;
    const int y = p.to_pixel(q).y;
    cv::line(img, {p.area.x, y}, {p.area.x + p.area.width, y}, kGrid, 1);
    const std::string s = mm_label(v);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(s, kFont, kFontScale, 1, &baseline);
    text(img, s, {p.area.x - size.width - 6, y + 5});
  }
  text_centred(img, axis_name(p.horizontal), {p.area.x + p.area.width / 2, p.area.y + p.area.height + 37});
  text(img, axis_name(p.vertical), {p.area.x - kLeft + 5, p.area.y - 8});
  text_centred(img, title, {p.area.x + p.area.width / 2, p.area.y - 10}, 0.5);
}

void draw_points(cv::Mat& img, const ScenePanel& p, const std::vector<Eigen::Vector3d>& points,
                 const std::vector<cv::Vec3b>& colours, const cv::Vec3b& fallback, int radius, bool ring,
                 int depth_axis, bool nearer_is_larger) {
  // Painter's order: the points nearest the viewer are drawn last.
  std::vector<std::size_t> order(points.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return nearer_is_larger ? points[a][depth_axis] < points[b][depth_axis]
                            : points[a][depth_axis] > points[b][depth_axis];
  });
  cv::Mat roi = img(p.area);
  const cv::Point offset = p.area.tl();
  if (ring)  // all rings first: a ring must not hide a neighbour's dot
    for (std::size_t i : order)
      cv::circle(roi, p.to_pixel(points[i]) - offset, radius + 1, cv::Scalar(255, 255, 255), cv::FILLED, cv::LINE_AA);
  for (std::size_t i : order)
    cv::circle(roi, p.to_pixel(points[i]) - offset, radius, scalar(colours.empty() ? fallback : colours[i]), cv::FILLED,
               cv::LINE_AA);
}

void draw_panel(cv::Mat& img, const ScenePanel& p, const ScenePlotInput& in, const std::string& title, int depth_axis,
                bool nearer_is_larger) {
  draw_axes(img, p, title);
  draw_points(img, p, in.model, in.model_colours, kModelGrey, 1, false, depth_axis, nearer_is_larger);
  // The map on top, each point ringed in white so that it shows on every label colour.
  draw_points(img, p, in.map, {}, kMap, 2, true, depth_axis, nearer_is_larger);
  cv::Mat roi = img(p.area);
  const cv::Point offset = p.area.tl();
  std::vector<cv::Point> path;
  for (const auto& q : in.path) path.push_back(p.to_pixel(q) - offset);
  if (path.size() > 1) cv::polylines(roi, path, false, scalar(kPath), 2, cv::LINE_AA);
  if (in.target_estimated)
    cv::drawMarker(roi, p.to_pixel(*in.target_estimated) - offset, scalar(kEstimated), cv::MARKER_TILTED_CROSS, 16, 2);
  if (in.target_true) cv::drawMarker(roi, p.to_pixel(*in.target_true) - offset, scalar(kTrue), cv::MARKER_CROSS, 16, 2);
  cv::rectangle(img, p.area, kBlack, 1);
}

void draw_legend(cv::Mat& img, const ScenePlotInput& in, cv::Point at) {
  auto swatch = [&](const std::string& name, const cv::Vec3b& c, int kind) {
    const cv::Point centre(at.x + 8, at.y - 5);
    if (kind == 0) cv::rectangle(img, centre - cv::Point(5, 5), centre + cv::Point(5, 5), scalar(c), cv::FILLED);
    if (kind == 1) cv::line(img, centre - cv::Point(9, 0), centre + cv::Point(9, 0), scalar(c), 2, cv::LINE_AA);
    if (kind == 2) cv::drawMarker(img, centre, scalar(c), cv::MARKER_TILTED_CROSS, 12, 2);
    if (kind == 3) cv::drawMarker(img, centre, scalar(c), cv::MARKER_CROSS, 12, 2);
    text(img, name, {at.x + 24, at.y});
    at.y += 20;
  };
  text(img, "legend", {at.x, at.y}, 0.5);
  at.y += 24;
  if (!in.map.empty()) swatch("SLAM map point", kMap, 0);
  if (in.path.size() > 1) swatch("tool path", kPath, 1);
  if (in.target_estimated) swatch("estimated " + in.target_name, kEstimated, 2);
  if (in.target_true) swatch("true " + in.target_name, kTrue, 3);
  if (!in.model.empty()) {
    at.y += 8;
    text(img, "registered model:", {at.x, at.y});
    at.y += 20;
    if (in.model_legend.empty()) swatch("model point", kModelGrey, 0);
    for (const auto& [name, colour] : in.model_legend) swatch(name, colour, 0);
  }
}

}  // namespace

std::string ScenePlotOptions::validate() const {
  const int min_width = kLegend + kLeft + kRight + 100, min_height = kTop + kGap + kBottom + 100;
  if (width < min_width) return "width must be >= " + std::to_string(min_width) + " px, got " + std::to_string(width);
  if (height < min_height)
    return "height must be >= " + std::to_string(min_height) + " px, got " + std::to_string(height);
  return {};
}

cv::Point ScenePanel::to_pixel(const Eigen::Vector3d& p) const {
  const double u = area.x + (p[horizontal] - h0) / (h1 - h0) * area.width;
  const double v = area.y + area.height - (p[vertical] - v0) / (v1 - v0) * area.height;
  return {static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))};
}

ScenePlotLayout scene_plot_layout(const ScenePlotInput& in, const ScenePlotOptions& o) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  auto extend = [&](const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const auto* set : {&in.model, &in.map, &in.path})
    for (const auto& p : *set) extend(p);
  if (in.target_estimated) extend(*in.target_estimated);
  if (in.target_true) extend(*in.target_true);
  if (!(lo.array() <= hi.array()).all()) lo = hi = Eigen::Vector3d::Zero();
  // A margin of 5% (at least 5 mm) around everything.
  const Eigen::Vector3d margin = ((hi - lo) * 0.05).cwiseMax(Eigen::Vector3d::Constant(0.005));
  lo -= margin;
  hi += margin;
  const Eigen::Vector3d range = hi - lo, centre = 0.5 * (hi + lo);
  // Top view above the side view, one scale (px per m) for both, x aligned.
  const int aw = o.width - kLegend - kLeft - kRight, ah = o.height - kTop - kGap - kBottom;
  const double scale = std::min(aw / range.x(), ah / (range.y() + range.z()));
  const int top_h = static_cast<int>(std::lround(ah * range.y() / (range.y() + range.z())));
  ScenePlotLayout l;
  l.top.area = cv::Rect(kLeft, kTop, aw, top_h);
  l.side.area = cv::Rect(kLeft, kTop + top_h + kGap, aw, ah - top_h);
  l.top.horizontal = l.side.horizontal = 0;
  l.top.vertical = 1;
  l.side.vertical = 2;
  const double half_h = 0.5 * aw / scale;
  l.top.h0 = l.side.h0 = centre.x() - half_h;
  l.top.h1 = l.side.h1 = centre.x() + half_h;
  l.top.v0 = centre.y() - 0.5 * l.top.area.height / scale;
  l.top.v1 = centre.y() + 0.5 * l.top.area.height / scale;
  l.side.v0 = centre.z() - 0.5 * l.side.area.height / scale;
  l.side.v1 = centre.z() + 0.5 * l.side.area.height / scale;
  return l;
}

cv::Mat render_scene_plot(const ScenePlotInput& in, const ScenePlotOptions& o) {
  if (auto problem = o.validate(); !problem.empty()) throw std::invalid_argument("scene plot: " + problem);
  if (!in.model_colours.empty() && in.model_colours.size() != in.model.size())
    throw std::invalid_argument("scene plot: " + std::to_string(in.model_colours.size()) + " model colours for " +
                                std::to_string(in.model.size()) + " model points");
  cv::Mat img(o.height, o.width, CV_8UC3, cv::Scalar(255, 255, 255));
  text(img, o.title, {10, 22}, 0.55);
  const ScenePlotLayout l = scene_plot_layout(in, o);
  draw_panel(img, l.top, in, "top view (x-y)", 2, true);
  draw_panel(img, l.side, in, "side view (x-z), from the front", 1, false);
  draw_legend(img, in, {o.width - kLegend + 15, kTop + 10});
  return img;
}

cv::Vec3b scene_plot_map_colour() { return kMap; }
cv::Vec3b scene_plot_path_colour() { return kPath; }
cv::Vec3b scene_plot_estimated_colour() { return kEstimated; }
cv::Vec3b scene_plot_true_colour() { return kTrue; }

}  // namespace mspipe::tasks
