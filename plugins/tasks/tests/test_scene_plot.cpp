// The scene plot: image size, one scale in both panels, and known points drawn
// where the layout puts them, in their colours.
#include <gtest/gtest.h>

#include <stdexcept>

#include "scene_plot.hpp"

using namespace mspipe::tasks;

namespace {

ScenePlotInput box_scene() {
  ScenePlotInput in;
  // A 200 x 100 x 40 mm box of model points in one label colour, corners at known places.
  for (double x : {-0.1, 0.1})
    for (double y : {-0.05, 0.05})
      for (double z : {0.0, 0.04}) in.model.emplace_back(x, y, z);
  in.model_colours.assign(in.model.size(), cv::Vec3b(255, 0, 255));  // magenta (bladder)
  in.model_legend = {{"bladder", cv::Vec3b(255, 0, 255)}};
  in.map = {{-0.03, 0.0, 0.02}};
  in.path = {{0.06, -0.03, 0.03}, {0.06, 0.03, 0.03}};
  in.target_estimated = Eigen::Vector3d(0.02, 0.02, 0.01);
  in.target_true = Eigen::Vector3d(-0.02, -0.02, 0.03);
  in.target_name = "bladder_apex";
  return in;
}

cv::Vec3b at(const cv::Mat& img, cv::Point p) { return img.at<cv::Vec3b>(p.y, p.x); }

}  // namespace

TEST(ScenePlot, ImageHasTheRequestedSize) {
  ScenePlotOptions o;
  o.width = 900;
  o.height = 700;
  const cv::Mat img = render_scene_plot(box_scene(), o);
  EXPECT_EQ(img.cols, 900);
  EXPECT_EQ(img.rows, 700);
  EXPECT_EQ(img.type(), CV_8UC3);
}

TEST(ScenePlot, LayoutKeepsOneScaleAndAlignsX) {
  const ScenePlotInput in = box_scene();
  const ScenePlotOptions o;
  const ScenePlotLayout l = scene_plot_layout(in, o);
  const double sx = l.top.area.width / (l.top.h1 - l.top.h0);
  const double sy = l.top.area.height / (l.top.v1 - l.top.v0);
  const double sz = l.side.area.height / (l.side.v1 - l.side.v0);
  EXPECT_NEAR(sx, sy, 1e-6 * sx);
  EXPECT_NEAR(sx, sz, 1e-6 * sx);
  // The top view is above the side view; one x lands at one column in both.
  EXPECT_LT(l.top.area.y + l.top.area.height, l.side.area.y);
  const Eigen::Vector3d p(0.05, 0.01, 0.02);
  EXPECT_EQ(l.top.to_pixel(p).x, l.side.to_pixel(p).x);
  // Everything is inside its panel, up (y, z) is up in the image.
  for (const auto& q : in.model) {
    EXPECT_TRUE(l.top.area.contains(l.top.to_pixel(q)));
    EXPECT_TRUE(l.side.area.contains(l.side.to_pixel(q)));
  }
  EXPECT_LT(l.top.to_pixel({0, 0.05, 0}).y, l.top.to_pixel({0, -0.05, 0}).y);
  EXPECT_LT(l.side.to_pixel({0, 0, 0.04}).y, l.side.to_pixel({0, 0, 0}).y);
  // The box's centre is the panels' centre.
  const cv::Point c = l.top.to_pixel({0, 0, 0.02});
  EXPECT_NEAR(c.x, l.top.area.x + l.top.area.width / 2.0, 1.0);
  EXPECT_NEAR(c.y, l.top.area.y + l.top.area.height / 2.0, 1.0);
}

TEST(ScenePlot, KnownPointsLandAtTheirPixelsInTheirColours) {
  const ScenePlotInput in = box_scene();
  const ScenePlotOptions o;
  const cv::Mat img = render_scene_plot(in, o);
  const ScenePlotLayout l = scene_plot_layout(in, o);
  for (const ScenePanel* p : {&l.top, &l.side}) {
    EXPECT_EQ(at(img, p->to_pixel(in.map[0])), scene_plot_map_colour());
    EXPECT_EQ(at(img, p->to_pixel(*in.target_estimated)), scene_plot_estimated_colour());
    EXPECT_EQ(at(img, p->to_pixel(*in.target_true)), scene_plot_true_colour());
    EXPECT_EQ(at(img, p->to_pixel(in.model[0])), cv::Vec3b(255, 0, 255));
  }
  // The path's middle, in the top view, is drawn in the path colour.
  EXPECT_EQ(at(img, l.top.to_pixel({0.06, 0.0, 0.03})), scene_plot_path_colour());
  // A place with nothing is white.
  EXPECT_EQ(at(img, l.top.to_pixel({-0.07, 0.035, 0})), cv::Vec3b(255, 255, 255));
}

TEST(ScenePlot, RejectsBadInput) {
  ScenePlotInput in = box_scene();
  in.model_colours.pop_back();
  EXPECT_THROW(render_scene_plot(in), std::invalid_argument);
  ScenePlotOptions o;
  o.width = 50;
  ASSERT_NE(o.validate(), "");
  EXPECT_NE(o.validate().find("width"), std::string::npos);
  EXPECT_NE(o.validate().find("50"), std::string::npos);
  // An empty scene still gives a picture (nothing drawn but the axes).
  EXPECT_EQ(render_scene_plot(ScenePlotInput{}).rows, ScenePlotOptions{}.height);
}
