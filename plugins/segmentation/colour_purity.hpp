// Instrument segmentation by colour purity (thesis section 4.3.6): metal and
// dark instrument surfaces are achromatic, tissue is chromatic, so a low
// saturation marks instrument pixels. The mask is then cleaned with a median
// filter (noise), an opening (isolated pixels), a closing (holes) and a
// minimum component area.
#pragma once

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace mspipe::segmentation {

enum class PurityMeasure {
  /// Eq. 4.11, S' = 1 - min(R,G,B) / max(R,G,B). The thesis prints the
  /// denominator as "max(R+G+B)"; we read it per pixel as max(R,G,B), the
  /// only reading that is a point operation stretching high values as the
  /// text describes (an image-wide maximum of R+G+B would make every dark
  /// pixel, the instruments' black shafts included, look saturated).
  kModified,
  /// Eq. 4.10, the HSI saturation S = 1 - 3 min(R,G,B) / (R+G+B).
  kStandard,
};

/// Parses "modified" or "standard"; nothing for any other text.
std::optional<PurityMeasure> parse_purity_measure(const std::string& text);

/// The colour purity of each pixel of a BGR image, CV_32FC1 in [0, 1]. Black
/// pixels (R = G = B = 0, the singularity of both measures) get 0.
cv::Mat colour_purity(const cv::Mat& bgr, PurityMeasure measure);

struct InstrumentSegmentationOptions {
  PurityMeasure measure = PurityMeasure::kModified;
  double max_purity = 0.25;  ///< a pixel is instrument when its purity is at most this
  /// Pixels darker than this (max channel, 0-255) are left out: below it the
  /// purity is dominated by quantisation. 0 keeps every pixel.
  int min_brightness = 8;
  int median_px = 5;      ///< median filter aperture on the mask (odd, 1: none)
  int open_px = 5;        ///< opening kernel (elliptic), 0: none
  int close_px = 9;       ///< closing kernel (elliptic), 0: none
  int min_area_px = 300;  ///< smaller connected components are dropped, 0: keep all

  /// The first violated bound, naming the field and the value; nothing when valid.
  std::string validate() const;
};

/// The instrument mask of a BGR image: CV_8UC1, 255 on instruments, 0 elsewhere.
cv::Mat segment_instruments(const cv::Mat& bgr, const InstrumentSegmentationOptions& options);

}  // namespace mspipe::segmentation
