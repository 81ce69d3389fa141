// sensors.record's folder replays exactly through the TUM RGB-D reader.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include <opencv2/imgproc.hpp>

#include "frame_recorder.hpp"
#include "mspipe/error.hpp"
#include "scratch_dir.hpp"
#include "tum_rgbd_dataset.hpp"

using namespace mspipe;
using namespace mspipe::sensors;
namespace fs = std::filesystem;

namespace {

Frame make_frame(std::size_t i, bool stereo) {
  cv::RNG rng(i + 1);  // the same frame every time for the same index
  Frame f;
  f.timestamp = 1000.0 + static_cast<double>(i) / 30.0;
  f.image = cv::Mat(48, 64, CV_8UC3);
  rng.fill(f.image, cv::RNG::UNIFORM, 0, 255);
  f.depth = cv::Mat(48, 64, CV_32F);
  rng.fill(f.depth, cv::RNG::UNIFORM, 0.05, 0.3);
  f.labels = cv::Mat(48, 64, CV_8U);
  rng.fill(f.labels, cv::RNG::UNIFORM, 0, 8);
  f.mask = (f.labels == 7);
  f.camera.width = 64;
  f.camera.height = 48;
  f.camera.fx = f.camera.fy = 50.5;
  f.camera.cx = 31.5;
  f.camera.cy = 23.25;
  if (stereo) {
    f.right = cv::Mat(48, 64, CV_8UC3);
    rng.fill(f.right, cv::RNG::UNIFORM, 0, 255);
    f.camera_right = f.camera;
    f.T_left_right.translation() = Eigen::Vector3d(0.005, 0, 0);
  }
  return f;
}

fs::path temp_dir(const std::string& name) { return mspipe::testing::scratch_dir("rec-" + name); }

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

}  // namespace

TEST(Recorder, RoundTripIsExact) {
  const fs::path dir = temp_dir("roundtrip") / "rec";
  {
    FrameRecorder rec(dir, {});
    for (std::size_t i = 0; i < 5; ++i) {
      rec.add(make_frame(i, true));
      CameraPose p;
      p.timestamp = 1000.0 + static_cast<double>(i) / 30.0;
      p.T_world_camera.translation() = Eigen::Vector3d(0.1 * i, 0, 0);
      rec.add_pose(p);
    }
    EXPECT_FALSE(fs::exists(dir));  // nothing under the final name before finish()
    rec.finish();
  }
  TumRgbdSequence seq(dir, {});
  ASSERT_EQ(seq.size(), 5u);
  EXPECT_FALSE(seq.default_intrinsics());
  for (std::size_t i = 0; i < 5; ++i) {
    const Frame want = make_frame(i, true);
    const auto got = seq.read(i);
    ASSERT_TRUE(got);
    EXPECT_NEAR(got->timestamp, want.timestamp, 1e-9);
    EXPECT_TRUE(same(got->image, want.image)) << i;
    EXPECT_TRUE(same(got->depth, want.depth)) << i;
    EXPECT_TRUE(same(got->labels, want.labels)) << i;
    EXPECT_TRUE(same(got->mask, want.mask)) << i;
    EXPECT_TRUE(same(got->right, want.right)) << i;
    EXPECT_DOUBLE_EQ(got->camera.fx, 50.5);
    EXPECT_DOUBLE_EQ(got->camera.cy, 23.25);
    EXPECT_NEAR((got->T_left_right.translation() - want.T_left_right.translation()).norm(), 0, 1e-12);
  }
  ASSERT_TRUE(seq.groundtruth());
  EXPECT_EQ(seq.groundtruth()->poses.size(), 5u);
  EXPECT_NEAR(seq.groundtruth()->poses[4].T_world_camera.translation().x(), 0.4, 1e-9);
}

TEST(Recorder, Png16DepthIsQuantisedByTheScale) {
  const fs::path dir = temp_dir("png16") / "rec";
  RecorderOptions o;
  o.float_depth = false;
  FrameRecorder rec(dir, o);
  rec.add(make_frame(0, false));
  rec.finish();
  TumRgbdSequence seq(dir, {});
  const auto got = seq.read(0);
  ASSERT_TRUE(got);
  EXPECT_LE(cv::norm(got->depth, make_frame(0, false).depth, cv::NORM_INF), 0.5 / 5000.0 + 1e-7);
}

TEST(Recorder, AbandonedRecordingLeavesNothingAndForeignFoldersAreKept) {
  const fs::path root = temp_dir("abandon");
  {
    FrameRecorder rec(root / "rec", {});
    rec.add(make_frame(0, false));
  }  // destroyed without finish()
  EXPECT_TRUE(fs::is_empty(root));
  fs::create_directories(root / "precious");
  std::ofstream(root / "precious" / "thesis.tex") << "do not delete";
  FrameRecorder rec(root / "precious", {});
  rec.add(make_frame(0, false));
  EXPECT_THROW(rec.finish(), Error);
  EXPECT_TRUE(fs::exists(root / "precious" / "thesis.tex"));
}

// A recording holds frames of one size and type (its metadata and every reader take the first frame's):
// a frame of another size or channel count, or a mask of another size than its image, is refused.
TEST(Recorder, FramesOfAnotherSizeOrTypeAreRefused) {
  const fs::path root = temp_dir("sizes");
  FrameRecorder rec(root / "rec", {});
  rec.add(make_frame(0, false));
  Frame smaller = make_frame(1, false);
  cv::resize(smaller.image, smaller.image, cv::Size(32, 24));
  smaller.depth = smaller.labels = smaller.mask = cv::Mat();
  try {
    rec.add(smaller);
    ADD_FAILURE() << "a 32x24 frame after a 64x48 one was recorded";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("the recording's first frame was 64x48"), std::string::npos) << e.what();
  }
  Frame grey = make_frame(2, false);
  cv::cvtColor(grey.image, grey.image, cv::COLOR_BGR2GRAY);
  EXPECT_THROW(rec.add(grey), DataError);
  Frame bad_mask = make_frame(3, false);
  bad_mask.mask = cv::Mat::zeros(10, 10, CV_8U);
  EXPECT_THROW(rec.add(bad_mask), DataError);
  rec.add(make_frame(4, false));  // a consistent frame is still taken
  EXPECT_EQ(rec.frames(), 2u);
}

TEST(Recorder, TrailingSlashAndFloatImagesAndSparseMasks) {
  const fs::path root = temp_dir("slash");
  {
    FrameRecorder rec(root.string() + "/rec/", {});  // a trailing separator still names the folder "rec"
    for (std::size_t i = 0; i < 3; ++i) {
      Frame f = make_frame(i, false);
      f.image.convertTo(f.image, CV_32FC3, 1.0 / 255.0);  // a float image must survive (TIFF), not become 8-bit
      if (i == 1) f.mask.release();                       // masks on some frames only
      rec.add(f);
    }
    rec.finish();
  }
  ASSERT_TRUE(fs::exists(root / "rec" / "metadata.yaml"));
  TumRgbdSequence seq(root / "rec", {});
  ASSERT_EQ(seq.size(), 3u);  // the frame without a mask is kept
  for (std::size_t i = 0; i < 3; ++i) {
    const auto got = seq.read(i);
    ASSERT_TRUE(got);
    cv::Mat want;
    make_frame(i, false).image.convertTo(want, CV_32FC3, 1.0 / 255.0);
    EXPECT_TRUE(same(got->image, want)) << i;
    EXPECT_EQ(got->mask.empty(), i == 1) << i;
  }
}
