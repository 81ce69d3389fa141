#include "template_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

namespace mspipe::segmentation {
namespace {

cv::Mat to_grey(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image;
  if (image.type() == CV_8UC3) {
    cv::Mat g;
    cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
    return g;
  }
  throw std::invalid_argument("expected a CV_8UC1 or CV_8UC3 image, got OpenCV type " + std::to_string(image.type()));
}

/// Offset in (-0.5, 0.5) of a parabola's peak through three samples.
double parabola_peak(double left, double centre, double right) {
  const double d = left - 2.0 * centre + right;
  if (std::abs(d) < 1e-12) return 0.0;
  return std::clamp(0.5 * (left - right) / d, -0.5, 0.5);
}

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

bool inside(const cv::Rect2d& box, const cv::Size& size) {
  return box.x >= 0 && box.y >= 0 && box.x + box.width <= size.width && box.y + box.height <= size.height;
}

}  // namespace

std::string TemplateTrackerOptions::validate() const {
  if (match_method != 3 && match_method != 5)
    return "match_method = " + std::to_string(match_method) + " must be TM_CCORR_NORMED (3) or TM_CCOEFF_NORMED (5)";
  if (!(match_threshold > -1 && match_threshold <= 1))
    return "match_threshold = " + std::to_string(match_threshold) + " must lie in (-1, 1]";
  if (!(keep_threshold > -1 && keep_threshold <= 1))
    return "keep_threshold = " + std::to_string(keep_threshold) + " must lie in (-1, 1]";
  if (max_features < 1) return "max_features = " + std::to_string(max_features) + " must be >= 1";
  if (min_features < 1 || min_features > max_features)
    return "min_features = " + std::to_string(min_features) +
           " must lie in [1, max_features = " + std::to_string(max_features) + "]";
  if (!(feature_quality > 0 && feature_quality < 1))
    return "feature_quality = " + std::to_string(feature_quality) + " must lie in (0, 1)";
  if (!(feature_distance_px >= 0))
    return "feature_distance_px = " + std::to_string(feature_distance_px) + " must be >= 0";
  if (lk_window_px < 5 || lk_window_px % 2 == 0)
    return "lk_window_px = " + std::to_string(lk_window_px) + " must be odd and >= 5";
  if (lk_levels < 0 || lk_levels > 8) return "lk_levels = " + std::to_string(lk_levels) + " must lie in [0, 8]";
  if (!(max_flow_error_px > 0)) return "max_flow_error_px = " + std::to_string(max_flow_error_px) + " must be > 0";
  if (!(reseed_fraction >= 0 && reseed_fraction <= 1))
    return "reseed_fraction = " + std::to_string(reseed_fraction) + " must lie in [0, 1]";
  if (depth_window_px < 0 || depth_window_px > 100)
    return "depth_window_px = " + std::to_string(depth_window_px) + " must lie in [0, 100]";
  return {};
}

TemplateTracker::TemplateTracker(const cv::Mat& templ, const TemplateTrackerOptions& options) : options_(options) {
  if (const auto problem = options_.validate(); !problem.empty()) throw std::invalid_argument(problem);
  if (templ.empty()) throw std::invalid_argument("the template image is empty");
  template_ = to_grey(templ).clone();
  if (template_.cols < 4 || template_.rows < 4)
    throw std::invalid_argument("the template is " + std::to_string(template_.cols) + "x" +
                                std::to_string(template_.rows) + " pixels; at least 4x4 are needed");
}

bool TemplateTracker::detect(const cv::Mat& grey, TemplateTrack& track) {
  cv::Mat result;
  cv::matchTemplate(grey, template_, result, options_.match_method);
  double best = 0;
  cv::Point at;
  cv::minMaxLoc(result, nullptr, &best, nullptr, &at);
  if (!(best >= options_.match_threshold)) return false;
  double dx = 0, dy = 0;
  if (at.x > 0 && at.x + 1 < result.cols)
    dx = parabola_peak(result.at<float>(at.y, at.x - 1), best, result.at<float>(at.y, at.x + 1));
  if (at.y > 0 && at.y + 1 < result.rows)
    dy = parabola_peak(result.at<float>(at.y - 1, at.x), best, result.at<float>(at.y + 1, at.x));
  track.box = cv::Rect2d(at.x + dx, at.y + dy, template_.cols, template_.rows);
  track.score = best;
  track.detected = true;
  ++detections_;
  seed_features(grey, track.box);
  return true;
}

void TemplateTracker::seed_features(const cv::Mat& grey, const cv::Rect2d& box) {
  cv::Mat mask = cv::Mat::zeros(grey.size(), CV_8UC1);
  // A margin inside the box keeps the features on the object, not its surroundings.
  const double margin = 0.1 * std::min(box.width, box.height);
  const cv::Rect inner =
      cv::Rect(cv::Point(static_cast<int>(std::ceil(box.x + margin)), static_cast<int>(std::ceil(box.y + margin))),
               cv::Point(static_cast<int>(std::floor(box.x + box.width - margin)),
                         static_cast<int>(std::floor(box.y + box.height - margin)))) &
      cv::Rect(0, 0, grey.cols, grey.rows);
  points_.clear();
  if (inner.area() > 0) {
    mask(inner).setTo(255);
    cv::goodFeaturesToTrack(grey, points_, options_.max_features, options_.feature_quality,
                            options_.feature_distance_px, mask, 3, false);
  }
  seeded_ = points_.size();
}

double TemplateTracker::box_score(const cv::Mat& grey, const cv::Rect2d& box) const {
  if (!inside(box, grey.size())) return std::nan("");
  // Sample the box at its sub-pixel position, then compare with the template.
  cv::Mat patch;
  cv::getRectSubPix(grey, template_.size(),
                    cv::Point2f(static_cast<float>(box.x + 0.5 * (template_.cols - 1)),
                                static_cast<float>(box.y + 0.5 * (template_.rows - 1))),
                    patch);
  cv::Mat result;
  cv::matchTemplate(patch, template_, result, options_.match_method);
  return result.at<float>(0, 0);
}

void TemplateTracker::locate_3d(const cv::Mat& depth, const CameraModel& camera, double timestamp,
                                TemplateTrack& track) {
  if (depth.empty() || depth.type() != CV_32FC1 || !camera.valid()) return;
  const int r = options_.depth_window_px;
  const int cx = static_cast<int>(std::lround(track.centre.x)), cy = static_cast<int>(std::lround(track.centre.y));
  std::vector<double> values;
  for (int y = std::max(0, cy - r); y <= std::min(depth.rows - 1, cy + r); ++y) {
    const float* d = depth.ptr<float>(y);
    for (int x = std::max(0, cx - r); x <= std::min(depth.cols - 1, cx + r); ++x) {
      if (std::isfinite(d[x]) && d[x] > 0) values.push_back(d[x]);
    }
  }
  if (values.empty()) return;
  track.position = camera.unproject(track.centre.x, track.centre.y, median(values));
  track.has_position = true;
  if (last_.tracked && last_.has_position && timestamp > last_time_) {
    track.velocity = (track.position - last_.position) / (timestamp - last_time_);
    track.has_velocity = true;
  }
}

TemplateTrack TemplateTracker::update(const cv::Mat& image, const cv::Mat& depth, const CameraModel& camera,
                                      double timestamp) {
  const cv::Mat grey = to_grey(image);
  if (template_.cols > grey.cols || template_.rows > grey.rows) {
    throw std::invalid_argument("the template (" + std::to_string(template_.cols) + "x" +
                                std::to_string(template_.rows) + ") is larger than the image (" +
                                std::to_string(grey.cols) + "x" + std::to_string(grey.rows) + ")");
  }
  if (!depth.empty() && depth.size() != grey.size()) {
    throw std::invalid_argument("the depth image (" + std::to_string(depth.cols) + "x" + std::to_string(depth.rows) +
                                ") is not registered to the image (" + std::to_string(grey.cols) + "x" +
                                std::to_string(grey.rows) + ")");
  }
  TemplateTrack track;
  if (last_.tracked && !points_.empty() && !previous_.empty()) {
    // Pyramidal Lucas-Kanade, forward then backward: a feature whose backward
    // track misses its start is on an occlusion boundary or has left the view.
    std::vector<cv::Point2f> next, back;
    std::vector<std::uint8_t> status, status_back;
    std::vector<float> err;
    const cv::Size window(options_.lk_window_px, options_.lk_window_px);
    const cv::TermCriteria stop(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
    cv::calcOpticalFlowPyrLK(previous_, grey, points_, next, status, err, window, options_.lk_levels, stop);
    cv::calcOpticalFlowPyrLK(grey, previous_, next, back, status_back, err, window, options_.lk_levels, stop);
    std::vector<cv::Point2f> kept;
    std::vector<double> dx, dy;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      if (!status[i] || !status_back[i]) continue;
      if (cv::norm(back[i] - points_[i]) > options_.max_flow_error_px) continue;
      if (next[i].x < 0 || next[i].y < 0 || next[i].x > grey.cols - 1 || next[i].y > grey.rows - 1) continue;
      kept.push_back(next[i]);
      dx.push_back(next[i].x - points_[i].x);
      dy.push_back(next[i].y - points_[i].y);
    }
    if (static_cast<int>(kept.size()) >= options_.min_features) {
      track.box = last_.box;
      track.box.x += median(dx);
      track.box.y += median(dy);
      track.score = box_score(grey, track.box);
      // A box that leaves the image cannot be verified: tracking ends there,
      // and matching finds the object again once it is whole in view.
      if (std::isfinite(track.score) && track.score >= options_.keep_threshold) {
        track.tracked = true;
        points_ = std::move(kept);
        if (static_cast<double>(points_.size()) < options_.reseed_fraction * static_cast<double>(seeded_))
          seed_features(grey, track.box);
      }
    }
    if (!track.tracked) ++losses_;
  }
  if (!track.tracked) {
    track = TemplateTrack{};
    track.tracked = detect(grey, track);
    if (!track.tracked) points_.clear();
  }
  if (track.tracked) {
    track.centre = cv::Point2d(track.box.x + 0.5 * (track.box.width - 1), track.box.y + 0.5 * (track.box.height - 1));
    track.features = static_cast<int>(points_.size());
    locate_3d(depth, camera, timestamp, track);
  }
  previous_ = grey.clone();
  last_ = track;
  last_time_ = timestamp;
  return track;
}

}  // namespace mspipe::segmentation
