#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "trajectory_plot.hpp"

namespace mspipe::eval {
namespace {

int non_white(const cv::Mat& img) {
  cv::Mat mask;
  cv::inRange(img, cv::Scalar(250, 250, 250), cv::Scalar(255, 255, 255), mask);
  return static_cast<int>(mask.total()) - cv::countNonZero(mask);
}

TEST(Plot, DrawsBothPanels) {
  Trajectory gt, est;
  for (int i = 0; i < 50; ++i) {
    const double s = 0.1 * i;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(std::cos(s), std::sin(s), 0.1 * s);
    gt.poses.push_back({s, T});
    T.translation() += Eigen::Vector3d(0.01 * std::sin(3 * s), 0.0, 0.0);
    est.poses.push_back({s, T});
  }
  const TrajectoryEvaluation r = evaluate_trajectory(gt, est);
  TrajectoryPlotOptions options;
  options.title = "synthetic";
  const cv::Mat img = render_trajectory_plot(r, options);
  ASSERT_EQ(img.cols, 1000);
  ASSERT_EQ(img.rows, 500);
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_GT(non_white(img(cv::Rect(0, 60, 500, 380))), 2000);
  EXPECT_GT(non_white(img(cv::Rect(500, 60, 500, 380))), 2000);
}

}  // namespace
}  // namespace mspipe::eval
