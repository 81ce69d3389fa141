// Dot (blob) grid detection for laparoscope calibration (thesis section 2.9.2):
// cv::SimpleBlobDetector with area and circularity filters finds the dots, the
// four large fiducial dots fix the grid's indexing through a homography, and the
// indexing grows outward dot by dot (robust to strong lens distortion). Partial
// views are fine: every dot found is returned with its index.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace mspipe::calibration {

struct DotGridOptions {
  int rows = 18;
  int cols = 25;
  double spacing = 5.0;  ///< between dot centres, in the unit of the model points (mm)
  /// Row-major indexes of the four large dots, in the order: top-left, top-right,
  /// bottom-left, bottom-right as seen in an upright view.
  std::vector<int> fiducials = {133, 141, 308, 316};
  double detect_scale = 0.5;  ///< the image is resized by this for blob detection, then centres are refined
  double min_area_px = 30;    ///< blob area bounds, at detection scale
  double max_area_px = 20000;
  double min_circularity = 0.6;
  int blob_color = 0;             ///< 0: dark dots on a light board; 255: light dots
  double fiducial_ratio = 1.3;    ///< fiducials are at least this much larger (diameter) than the median dot
  double match_tolerance = 0.35;  ///< accept a dot within this fraction of the local spacing of its prediction
  int min_dots = 20;              ///< fewer indexed dots: the view is rejected

  std::string validate() const;
};

struct DotGridDetection {
  bool found = false;
  std::string reason;               ///< why not found
  std::vector<int> ids;             ///< row-major dot indexes
  std::vector<cv::Point2f> image;   ///< full-resolution centres, one per id
  std::vector<cv::Point3f> object;  ///< model points (col * spacing, row * spacing, 0), one per id
  int blobs = 0;                    ///< blobs the detector found
};

DotGridDetection detect_dotgrid(const cv::Mat& image, const DotGridOptions& options);

/// Model point of a row-major dot index.
cv::Point3f dotgrid_model_point(int id, const DotGridOptions& options);

/// The ids, object points and both images' points of the dots found in both views of a pair.
void common_dots(const DotGridDetection& left, const DotGridDetection& right, std::vector<cv::Point3f>& object,
                 std::vector<cv::Point2f>& left_points, std::vector<cv::Point2f>& right_points);

}  // namespace mspipe::calibration
