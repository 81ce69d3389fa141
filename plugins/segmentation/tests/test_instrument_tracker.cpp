#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "instrument_tracker.hpp"
#include "synthetic_endoscope.hpp"
#include "synthetic_sequences.hpp"

namespace mspipe::segmentation {
namespace {

// A textured "instrument" translating by a known step over a flat background:
// every feature tracked from one frame to the next moves by that step, and the
// cloud of the masked pixels is the plane at the known depth.
TEST(InstrumentTracker, FeaturesFollowAKnownMotion) {
  const cv::Mat tool = testing::textured_patch(80, 9);
  const cv::Point2d step(2.5, -1.25);
  CameraModel cam;
  cam.width = 320;
  cam.height = 240;
  cam.fx = cam.fy = 300;
  cam.cx = 159.5;
  cam.cy = 119.5;
  InstrumentTrackerOptions o;
  o.cloud_stride_px = 4;
  InstrumentTracker tracker(o);
  std::map<std::uint64_t, cv::Point2f> previous;
  std::vector<double> dx, dy;
  for (int k = 0; k < 12; ++k) {
    cv::Mat image(240, 320, CV_8UC3, cv::Scalar(70, 80, 180));
    cv::Mat mask = cv::Mat::zeros(240, 320, CV_8UC1);
    const cv::Point2d at(100 + k * step.x, 90 + k * step.y);
    const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, at.x, 0, 1, at.y);
    cv::warpAffine(tool, image, M, image.size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
    cv::warpAffine(cv::Mat(80, 80, CV_8UC1, cv::Scalar(255)), mask, M, mask.size(), cv::INTER_NEAREST,
                   cv::BORDER_TRANSPARENT);
    const cv::Mat depth(240, 320, CV_32FC1, cv::Scalar(0.06f));
    const InstrumentTrack t = tracker.update(image, mask, depth, cam);
    ASSERT_TRUE(t.valid);
    EXPECT_GT(t.features.size(), 30u);
    for (const TrackedFeature& f : t.features) {
      EXPECT_NE(mask.at<std::uint8_t>(cvRound(f.point.y), cvRound(f.point.x)), 0);
      const auto it = previous.find(f.id);
      if (it == previous.end()) continue;
      // Features near the tool's edge see some of the still background.
      EXPECT_NEAR(f.point.x - it->second.x, step.x, 0.3);
      EXPECT_NEAR(f.point.y - it->second.y, step.y, 0.3);
      dx.push_back(f.point.x - it->second.x);
      dy.push_back(f.point.y - it->second.y);
    }
    if (k > 0) {
      EXPECT_GT(t.tracked, 20);
    }
    previous.clear();
    for (const TrackedFeature& f : t.features) previous[f.id] = f.point;
    // The cloud: every 4th masked pixel, on the plane z = 0.06 m.
    ASSERT_FALSE(t.cloud.empty());
    for (const ColouredPoint& p : t.cloud) EXPECT_FLOAT_EQ(p.position.z(), 0.06f);
  }
  ASSERT_GT(dx.size(), 300u);
  std::nth_element(dx.begin(), dx.begin() + dx.size() / 2, dx.end());
  std::nth_element(dy.begin(), dy.begin() + dy.size() / 2, dy.end());
  EXPECT_NEAR(dx[dx.size() / 2], step.x, 0.02);
  EXPECT_NEAR(dy[dy.size() / 2], step.y, 0.02);
}

// On the synthetic scene with its ground-truth mask: the tracker keeps
// features on the moving tools over a sequence and carries most of them over
// from frame to frame (the tools are uniformly coloured: features sit on
// their edges, highlights and jaws).
TEST(InstrumentTracker, FollowsTheSyntheticInstruments) {
  synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
  o.width = 320;
  o.height = 240;
  o.seed = 8;
  o.tof = false;
  o.gt_points = 0;
  const synthetic::SyntheticEndoscope scene(o);
  InstrumentTracker tracker({});
  double carried = 0;
  int frames = 0;
  for (std::uint64_t k = 0; k < 20; ++k) {
    const Frame f = scene.render(k).frame;
    const InstrumentTrack t = tracker.update(f.image, f.mask, f.depth, f.camera);
    ASSERT_TRUE(t.valid) << "frame " << k;
    ASSERT_FALSE(t.cloud.empty());
    if (k > 0) {
      carried += static_cast<double>(t.tracked) / static_cast<double>(t.features.size());
      ++frames;
    }
  }
  EXPECT_GT(carried / frames, 0.5);
}

TEST(InstrumentTracker, BadInputs) {
  InstrumentTrackerOptions o;
  o.lk_window_px = 4;
  EXPECT_THROW(InstrumentTracker{o}, std::invalid_argument);
  InstrumentTracker t({});
  EXPECT_THROW(t.update(cv::Mat(10, 10, CV_8UC3), cv::Mat(9, 10, CV_8UC1), {}, {}), std::invalid_argument);
  EXPECT_THROW(t.update(cv::Mat(10, 10, CV_8UC3), cv::Mat(10, 10, CV_8UC1), cv::Mat(10, 10, CV_16UC1), {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::segmentation
