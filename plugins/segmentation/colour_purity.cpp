#include "colour_purity.hpp"

#include <algorithm>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace mspipe::segmentation {

std::optional<PurityMeasure> parse_purity_measure(const std::string& text) {
  if (text == "modified") return PurityMeasure::kModified;
  if (text == "standard") return PurityMeasure::kStandard;
  return std::nullopt;
}

cv::Mat colour_purity(const cv::Mat& bgr, PurityMeasure measure) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw std::invalid_argument("colour_purity needs a CV_8UC3 BGR image");
  cv::Mat out(bgr.size(), CV_32FC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const int b = p[x][0], g = p[x][1], r = p[x][2];
      const int lo = std::min({b, g, r});
      if (measure == PurityMeasure::kModified) {
        const int hi = std::max({b, g, r});
        o[x] = hi == 0 ? 0.0f : 1.0f - static_cast<float>(lo) / static_cast<float>(hi);
      } else {
        const int sum = b + g + r;
        o[x] = sum == 0 ? 0.0f : 1.0f - 3.0f * static_cast<float>(lo) / static_cast<float>(sum);
      }
    }
  }
  return out;
}

std::string InstrumentSegmentationOptions::validate() const {
  if (!(max_purity > 0 && max_purity < 1)) return "max_purity = " + std::to_string(max_purity) + " must lie in (0, 1)";
  if (min_brightness < 0 || min_brightness > 254)
    return "min_brightness = " + std::to_string(min_brightness) + " must lie in [0, 254]";
  if (median_px < 1 || median_px % 2 == 0 || median_px > 31)
    return "median_px = " + std::to_string(median_px) + " must be odd and in [1, 31]";
  if (open_px < 0 || open_px > 101) return "open_px = " + std::to_string(open_px) + " must lie in [0, 101]";
  if (close_px < 0 || close_px > 101) return "close_px = " + std::to_string(close_px) + " must lie in [0, 101]";
  if (min_area_px < 0) return "min_area_px = " + std::to_string(min_area_px) + " must be >= 0";
  return {};
}

namespace {

void morphology(cv::Mat& mask, int op, int size) {
  if (size <= 1) return;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(size, size));
  cv::morphologyEx(mask, mask, op, kernel);
}

void drop_small_components(cv::Mat& mask, int min_area) {
  if (min_area <= 0) return;
  cv::Mat ids, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, ids, stats, centroids, 8, CV_32S);
  std::vector<std::uint8_t> keep(static_cast<std::size_t>(n), 0);
  for (int i = 1; i < n; ++i) keep[static_cast<std::size_t>(i)] = stats.at<int>(i, cv::CC_STAT_AREA) >= min_area;
  for (int y = 0; y < mask.rows; ++y) {
    const int* id = ids.ptr<int>(y);
    std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < mask.cols; ++x) m[x] = keep[static_cast<std::size_t>(id[x])] ? 255 : 0;
  }
}

}  // namespace

cv::Mat segment_instruments(const cv::Mat& bgr, const InstrumentSegmentationOptions& options) {
  if (const auto problem = options.validate(); !problem.empty()) throw std::invalid_argument(problem);
  const cv::Mat purity = colour_purity(bgr, options.measure);
  cv::Mat mask(bgr.size(), CV_8UC1);
  const float threshold = static_cast<float>(options.max_purity);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y);
    const float* s = purity.ptr<float>(y);
    std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const int hi = std::max({p[x][0], p[x][1], p[x][2]});
      m[x] = (s[x] <= threshold && hi >= options.min_brightness) ? 255 : 0;
    }
  }
  if (options.median_px > 1) cv::medianBlur(mask, mask, options.median_px);
  morphology(mask, cv::MORPH_OPEN, options.open_px);
  morphology(mask, cv::MORPH_CLOSE, options.close_px);
  drop_small_components(mask, options.min_area_px);
  return mask;
}

}  // namespace mspipe::segmentation
