// Dot-grid detection with known answers: a rendered grid through a known
// homography (whole and partial), and the real laparoscope session.
#include <chrono>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calibration_files.hpp"
#include "camera_calibration.hpp"
#include "dotgrid_detection.hpp"

namespace mspipe::calibration {
namespace {

namespace fs = std::filesystem;

// Renders the 18x25 grid (model mm -> pixels through H), dark dots on white.
cv::Mat render_grid(const cv::Matx33d& H, cv::Size size, const DotGridOptions& o) {
  cv::Mat image(size, CV_8UC1, cv::Scalar(235));
  for (int id = 0; id < o.rows * o.cols; ++id) {
    const bool fiducial = std::find(o.fiducials.begin(), o.fiducials.end(), id) != o.fiducials.end();
    const cv::Point3f m = dotgrid_model_point(id, o);
    const double radius_mm = fiducial ? 1.6 : 1.0;
    std::vector<cv::Point2f> ring, out;
    for (int k = 0; k < 48; ++k) {
      const double a = 2 * M_PI * k / 48;
      ring.emplace_back(static_cast<float>(m.x + radius_mm * std::cos(a)),
                        static_cast<float>(m.y + radius_mm * std::sin(a)));
    }
    cv::perspectiveTransform(ring, out, cv::Mat(H));
    std::vector<cv::Point> poly;
    for (const auto& p : out)
      poly.emplace_back(static_cast<int>(std::lround(p.x * 16)), static_cast<int>(std::lround(p.y * 16)));
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(20), cv::LINE_AA, 4);
  }
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.8);
  return image;
}

TEST(DotGrid, IndexesARenderedGridThroughItsFiducials) {
  DotGridOptions o;
  const cv::Matx33d H(9.0, 0.8, 300, -0.6, 8.6, 150, 0.0004, 0.0002, 1);  // mm -> px, a tilted view
  const cv::Mat image = render_grid(H, cv::Size(1600, 1000), o);
  const DotGridDetection d = detect_dotgrid(image, o);
  ASSERT_TRUE(d.found) << d.reason;
  EXPECT_GE(d.ids.size(), 430u);
  for (std::size_t i = 0; i < d.ids.size(); ++i) {
    const cv::Point3f m = dotgrid_model_point(d.ids[i], o);
    std::vector<cv::Point2f> in = {cv::Point2f(m.x, m.y)}, out;
    cv::perspectiveTransform(in, out, cv::Mat(H));
    ASSERT_LT(cv::norm(out[0] - d.image[i]), 0.5) << "dot " << d.ids[i];
  }
}

TEST(DotGrid, PartialViewsKeepTheirIndexes) {
  DotGridOptions o;
  const cv::Matx33d H(9.0, 0.0, -20, 0.0, 9.0, -60, 0, 0, 1);  // the grid's left and top edges are outside
  const cv::Mat image = render_grid(H, cv::Size(1000, 800), o);
  const DotGridDetection d = detect_dotgrid(image, o);
  ASSERT_TRUE(d.found) << d.reason;
  EXPECT_LT(d.ids.size(), 450u);
  EXPECT_GT(d.ids.size(), 200u);
  for (std::size_t i = 0; i < d.ids.size(); ++i) {
    const cv::Point3f m = dotgrid_model_point(d.ids[i], o);
    EXPECT_LT(cv::norm(cv::Point2f(9 * m.x - 20, 9 * m.y - 60) - d.image[i]), 0.5) << "dot " << d.ids[i];
  }
}

TEST(DotGrid, NoGridAndBadOptionsAreReported) {
  DotGridOptions o;
  const DotGridDetection d = detect_dotgrid(cv::Mat(600, 800, CV_8UC1, cv::Scalar(200)), o);
  EXPECT_FALSE(d.found);
  EXPECT_FALSE(d.reason.empty());
  o.min_circularity = 1.5;
  ASSERT_NE(o.validate(), "");
  EXPECT_NE(o.validate().find("min_circularity = 1.5"), std::string::npos);
  EXPECT_THROW(detect_dotgrid(cv::Mat(10, 10, CV_8UC1), o), std::invalid_argument);
}

TEST(DotGrid, RealLaparoscopeSessionCalibrates) {
  const fs::path dir = fs::path(MSPIPE_SHARED_DATA) / "calib/laparoscope_dotgrid/10_54_44";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " is missing";
  DotGridOptions o;
  ObjectViews object;
  ImageViews image;
  const auto start = std::chrono::steady_clock::now();
  for (const auto& f : list_files(dir / "calib.left.images.*.png")) {
    const DotGridDetection d = detect_dotgrid(cv::imread(f.string(), cv::IMREAD_GRAYSCALE), o);
    std::cout << f.filename().string() << ": " << d.blobs << " blobs, " << d.ids.size() << " dots " << d.reason << "\n";
    if (!d.found) continue;
    object.push_back(d.object);
    image.push_back(d.image);
  }
  std::cout << "detection: " << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s for 10 images\n";
  ASSERT_GE(object.size(), 8u);
  const CameraCalibrationOptions co;
  const auto r = calibrate_camera(object, image, cv::Size(1920, 1080), co);
  for (double e : r.per_view_rms_px) std::cout << e << " ";
  std::cout << "rms " << r.rms_px << " K " << r.K << "\n";
  // Every view sits at 1.8-3.2 px whatever the centre refinement, detection scale or distortion model
  // (measured): a property of this recording (board flatness or print), not of the indexing.
  EXPECT_LT(r.rms_px, 3.5);
  const Eigen::MatrixXd ref = read_text_matrix(dir / "viking.calib.left.intrinsics.txt", 3, 3);
  EXPECT_NEAR(r.K(0, 0), ref(0, 0), 0.01 * ref(0, 0));
  EXPECT_NEAR(r.K(0, 2), ref(0, 2), 0.01 * ref(0, 2));
}

}  // namespace
}  // namespace mspipe::calibration
