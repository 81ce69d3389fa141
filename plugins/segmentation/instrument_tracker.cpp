#include "instrument_tracker.hpp"

#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

namespace mspipe::segmentation {

std::string InstrumentTrackerOptions::validate() const {
  if (max_features < 1) return "max_features = " + std::to_string(max_features) + " must be >= 1";
  if (!(feature_quality > 0 && feature_quality < 1))
    return "feature_quality = " + std::to_string(feature_quality) + " must lie in (0, 1)";
  if (!(feature_distance_px >= 0))
    return "feature_distance_px = " + std::to_string(feature_distance_px) + " must be >= 0";
  if (mask_erode_px < 0 || mask_erode_px > 50)
    return "mask_erode_px = " + std::to_string(mask_erode_px) + " must lie in [0, 50]";
  if (lk_window_px < 5 || lk_window_px % 2 == 0)
    return "lk_window_px = " + std::to_string(lk_window_px) + " must be odd and >= 5";
  if (lk_levels < 0 || lk_levels > 8) return "lk_levels = " + std::to_string(lk_levels) + " must lie in [0, 8]";
  if (!(max_flow_error_px > 0)) return "max_flow_error_px = " + std::to_string(max_flow_error_px) + " must be > 0";
  if (!(reseed_fraction >= 0 && reseed_fraction <= 1))
    return "reseed_fraction = " + std::to_string(reseed_fraction) + " must lie in [0, 1]";
  if (cloud_stride_px < 1) return "cloud_stride_px = " + std::to_string(cloud_stride_px) + " must be >= 1";
  return {};
}

InstrumentTracker::InstrumentTracker(const InstrumentTrackerOptions& options) : options_(options) {
  if (const auto problem = options_.validate(); !problem.empty()) throw std::invalid_argument(problem);
}

InstrumentTrack InstrumentTracker::update(const cv::Mat& image, const cv::Mat& mask, const cv::Mat& depth,
                                          const CameraModel& camera) {
  cv::Mat grey;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.type() == CV_8UC1) {
    grey = image;
  } else {
    throw std::invalid_argument("expected a CV_8UC1 or CV_8UC3 image, got OpenCV type " + std::to_string(image.type()));
  }
  if (mask.type() != CV_8UC1 || mask.size() != grey.size())
    throw std::invalid_argument("the instrument mask must be CV_8UC1 and of the image's size");
  if (!depth.empty() && (depth.type() != CV_32FC1 || depth.size() != grey.size()))
    throw std::invalid_argument("the depth must be CV_32FC1 and registered to the image (same size)");

  InstrumentTrack out;
  if (!features_.empty() && !previous_.empty()) {
    std::vector<cv::Point2f> from, next, back;
    for (const TrackedFeature& f : features_) from.push_back(f.point);
    std::vector<std::uint8_t> status, status_back;
    std::vector<float> err;
    const cv::Size window(options_.lk_window_px, options_.lk_window_px);
    const cv::TermCriteria stop(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
    cv::calcOpticalFlowPyrLK(previous_, grey, from, next, status, err, window, options_.lk_levels, stop);
    cv::calcOpticalFlowPyrLK(grey, previous_, next, back, status_back, err, window, options_.lk_levels, stop);
    std::vector<TrackedFeature> kept;
    for (std::size_t i = 0; i < from.size(); ++i) {
      if (!status[i] || !status_back[i] || cv::norm(back[i] - from[i]) > options_.max_flow_error_px) continue;
      const int x = static_cast<int>(std::lround(next[i].x)), y = static_cast<int>(std::lround(next[i].y));
      if (x < 0 || y < 0 || x >= grey.cols || y >= grey.rows || mask.at<std::uint8_t>(y, x) == 0) continue;
      TrackedFeature f = features_[i];
      f.point = next[i];
      ++f.age;
      kept.push_back(f);
    }
    features_ = std::move(kept);
  }
  out.tracked = static_cast<int>(features_.size());

  if (static_cast<double>(features_.size()) < options_.reseed_fraction * options_.max_features) {
    cv::Mat seed_mask = mask != 0;
    if (options_.mask_erode_px > 0) {
      const int k = 2 * options_.mask_erode_px + 1;
      cv::erode(seed_mask, seed_mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
    }
    // Keep new corners away from the features already tracked.
    const int r = std::max(1, static_cast<int>(std::lround(options_.feature_distance_px)));
    for (const TrackedFeature& f : features_) cv::circle(seed_mask, f.point, r, cv::Scalar(0), -1);
    const int wanted = options_.max_features - static_cast<int>(features_.size());
    std::vector<cv::Point2f> corners;
    if (wanted > 0 && cv::countNonZero(seed_mask) > 0) {
      cv::goodFeaturesToTrack(grey, corners, wanted, options_.feature_quality, options_.feature_distance_px, seed_mask,
                              3, false);
    }
    for (const cv::Point2f& c : corners) features_.push_back(TrackedFeature{next_id_++, c, 0});
    out.added = static_cast<int>(corners.size());
  }

  out.features = features_;
  out.valid = !features_.empty();
  if (out.valid) {
    cv::Point2d sum(0, 0);
    for (const TrackedFeature& f : features_) sum += cv::Point2d(f.point);
    out.centroid = sum / static_cast<double>(features_.size());
  }
  if (!depth.empty() && camera.valid()) {
    const bool colour = image.type() == CV_8UC3;
    for (int y = 0; y < mask.rows; y += options_.cloud_stride_px) {
      const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
      const float* d = depth.ptr<float>(y);
      for (int x = 0; x < mask.cols; x += options_.cloud_stride_px) {
        if (m[x] == 0 || !std::isfinite(d[x]) || d[x] <= 0) continue;
        ColouredPoint p;
        p.position = camera.unproject(x, y, d[x]).cast<float>();
        p.bgr = colour ? image.at<cv::Vec3b>(y, x) : cv::Vec3b::all(grey.at<std::uint8_t>(y, x));
        out.cloud.push_back(p);
      }
    }
  }
  previous_ = grey.clone();
  return out;
}

}  // namespace mspipe::segmentation
