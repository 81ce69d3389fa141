#include "dotgrid_detection.hpp"

#include "grey_image.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace mspipe::calibration {
namespace {

struct Blob {
  cv::Point2f p;  // full resolution
  float size;     // diameter, full resolution
};

// Intensity-weighted centroid of the dot around `p` at full resolution.
cv::Point2f refine_centre(const cv::Mat& grey, cv::Point2f p, float diameter, int blob_color) {
  const int r = std::max(2, static_cast<int>(std::ceil(0.75 * diameter)));
  const cv::Rect window =
      cv::Rect(static_cast<int>(std::lround(p.x)) - r, static_cast<int>(std::lround(p.y)) - r, 2 * r + 1, 2 * r + 1) &
      cv::Rect(0, 0, grey.cols, grey.rows);
  if (window.area() <= 0) return p;
  const cv::Mat roi = grey(window);
  double lo = 0, hi = 0;
  cv::minMaxLoc(roi, &lo, &hi);
  if (hi - lo < 10) return p;
  const double threshold = 0.5 * (lo + hi);
  double sw = 0, sx = 0, sy = 0;
  for (int y = 0; y < roi.rows; ++y) {
    const auto* row = roi.ptr<unsigned char>(y);
    for (int x = 0; x < roi.cols; ++x) {
      const double w = blob_color == 0 ? threshold - row[x] : row[x] - threshold;
      if (w <= 0) continue;
      sw += w;
      sx += w * (x + window.x);
      sy += w * (y + window.y);
    }
  }
  if (sw <= 0) return p;
  const cv::Point2f q(static_cast<float>(sx / sw), static_cast<float>(sy / sw));
  // A neighbour leaking into the window would pull the centre: keep the blob's own then.
  return cv::norm(q - p) < 0.25 * diameter ? q : p;
}

}  // namespace

std::string DotGridOptions::validate() const {
  auto bad = [](const std::string& field, double value, const std::string& bound) {
    std::ostringstream ss;
    ss << field << " = " << value << " " << bound;
    return ss.str();
  };
  if (rows < 3) return bad("rows", rows, "is below the minimum 3");
  if (cols < 3) return bad("cols", cols, "is below the minimum 3");
  if (!(spacing > 0)) return bad("spacing", spacing, "must be > 0");
  if (fiducials.size() != 4) return bad("fiducials (count)", static_cast<double>(fiducials.size()), "must be 4");
  for (int f : fiducials) {
    if (f < 0 || f >= rows * cols) return bad("fiducial index", f, "is outside [0, rows*cols)");
  }
  if (!(detect_scale > 0 && detect_scale <= 1)) return bad("detect_scale", detect_scale, "is outside (0, 1]");
  if (!(min_area_px > 0 && max_area_px > min_area_px))
    return bad("max_area_px", max_area_px, "must exceed min_area_px");
  if (!(min_circularity >= 0 && min_circularity <= 1))
    return bad("min_circularity", min_circularity, "is outside [0, 1]");
  if (blob_color != 0 && blob_color != 255) return bad("blob_color", blob_color, "must be 0 or 255");
  if (!(fiducial_ratio > 1)) return bad("fiducial_ratio", fiducial_ratio, "must be > 1");
  if (!(match_tolerance > 0 && match_tolerance < 0.5)) {
    return bad("match_tolerance", match_tolerance, "is outside (0, 0.5)");
  }
  if (min_dots < 4) return bad("min_dots", min_dots, "is below the minimum 4");
  return {};
}

cv::Point3f dotgrid_model_point(int id, const DotGridOptions& o) {
  return {static_cast<float>((id % o.cols) * o.spacing), static_cast<float>((id / o.cols) * o.spacing), 0.0f};
}

DotGridDetection detect_dotgrid(const cv::Mat& image, const DotGridOptions& o) {
  if (const auto problem = o.validate(); !problem.empty()) throw std::invalid_argument(problem);
  DotGridDetection d;
  if (image.empty()) {
    d.reason = "empty image";
    return d;
  }
  const cv::Mat grey = to_grey8(image);
  cv::Mat small = grey;
  if (o.detect_scale < 1) cv::resize(grey, small, cv::Size(), o.detect_scale, o.detect_scale, cv::INTER_AREA);

  cv::SimpleBlobDetector::Params p;
  p.filterByColor = true;
  p.blobColor = static_cast<unsigned char>(o.blob_color);
  p.filterByArea = true;
  p.minArea = static_cast<float>(o.min_area_px);
  p.maxArea = static_cast<float>(o.max_area_px);
  p.filterByCircularity = true;
  p.minCircularity = static_cast<float>(o.min_circularity);
  p.filterByInertia = true;
  p.minInertiaRatio = 0.2f;
  p.filterByConvexity = true;
  p.minConvexity = 0.85f;
  p.minThreshold = 20;
  p.maxThreshold = 220;
  p.thresholdStep = 10;
  p.minDistBetweenBlobs = 3;
  std::vector<cv::KeyPoint> keypoints;
  cv::SimpleBlobDetector::create(p)->detect(small, keypoints);
  d.blobs = static_cast<int>(keypoints.size());
  if (keypoints.size() < 8) {
    d.reason = "only " + std::to_string(keypoints.size()) + " blobs";
    return d;
  }
  std::vector<Blob> blobs;
  for (const auto& k : keypoints) {
    const float s = static_cast<float>(1.0 / o.detect_scale);
    blobs.push_back({k.pt * s, k.size * s});
  }
  for (auto& b : blobs) b.p = refine_centre(grey, b.p, b.size, o.blob_color);

  // Fiducials: the four largest blobs, clearly larger than the median dot.
  std::vector<std::size_t> by_size(blobs.size());
  for (std::size_t i = 0; i < blobs.size(); ++i) by_size[i] = i;
  std::sort(by_size.begin(), by_size.end(),
            [&](std::size_t a, std::size_t b) { return blobs[a].size > blobs[b].size; });
  std::vector<float> sizes;
  for (const auto& b : blobs) sizes.push_back(b.size);
  std::nth_element(sizes.begin(), sizes.begin() + static_cast<long>(sizes.size() / 2), sizes.end());
  const float median = sizes[sizes.size() / 2];
  if (blobs[by_size[3]].size < o.fiducial_ratio * median) {
    d.reason = "fewer than 4 fiducial dots (blobs larger than " + std::to_string(o.fiducial_ratio) + "x the median)";
    return d;
  }
  std::vector<cv::Point2f> fid;
  for (int i = 0; i < 4; ++i) fid.push_back(blobs[by_size[static_cast<std::size_t>(i)]].p);
  // Order them top-left, top-right, bottom-right, bottom-left around their centroid (image y down).
  cv::Point2f c(0, 0);
  for (const auto& f : fid) c += f * 0.25f;
  std::sort(fid.begin(), fid.end(), [&](const cv::Point2f& a, const cv::Point2f& b) {
    return std::atan2(a.y - c.y, a.x - c.x) < std::atan2(b.y - c.y, b.x - c.x);
  });
  const auto tl = std::min_element(fid.begin(), fid.end(),
                                   [](const cv::Point2f& a, const cv::Point2f& b) { return a.x + a.y < b.x + b.y; });
  std::rotate(fid.begin(), tl, fid.end());                                      // TL, TR, BR, BL
  const std::vector<cv::Point2f> fid_image = {fid[0], fid[1], fid[3], fid[2]};  // TL, TR, BL, BR
  std::vector<cv::Point2f> fid_model;
  for (int f : o.fiducials) {
    fid_model.emplace_back(static_cast<float>(f % o.cols), static_cast<float>(f / o.cols));
  }
  cv::Mat H = cv::findHomography(fid_model, fid_image, 0);
  if (H.empty()) {
    d.reason = "degenerate fiducial layout";
    return d;
  }

  // Grid index -> blob. Matching is one-to-one.
  const int n = o.rows * o.cols;
  std::vector<int> match(static_cast<std::size_t>(n), -1);
  std::vector<int> used(blobs.size(), -1);
  std::vector<cv::Point2f> pos(static_cast<std::size_t>(n));
  auto nearest = [&](cv::Point2f q, float tolerance) -> int {
    int best = -1;
    float best_d = tolerance;
    for (std::size_t i = 0; i < blobs.size(); ++i) {
      if (used[i] >= 0) continue;
      const float dist = static_cast<float>(cv::norm(blobs[i].p - q));
      if (dist < best_d) {
        best_d = dist;
        best = static_cast<int>(i);
      }
    }
    return best;
  };
  auto assign = [&](int id, int blob) {
    match[static_cast<std::size_t>(id)] = blob;
    used[static_cast<std::size_t>(blob)] = id;
    pos[static_cast<std::size_t>(id)] = blobs[static_cast<std::size_t>(blob)].p;
  };
  // Seed: the dots inside the fiducial rectangle (plus one ring), from the fiducial homography.
  int r0 = o.rows, r1 = 0, c0 = o.cols, c1 = 0;
  for (int f : o.fiducials) {
    r0 = std::min(r0, f / o.cols);
    r1 = std::max(r1, f / o.cols);
    c0 = std::min(c0, f % o.cols);
    c1 = std::max(c1, f % o.cols);
  }
  const cv::Matx33d h(H);
  auto project = [&](double col, double row) {
    const cv::Vec3d v = h * cv::Vec3d(col, row, 1);
    return cv::Point2f(static_cast<float>(v[0] / v[2]), static_cast<float>(v[1] / v[2]));
  };
  for (int r = r0; r <= r1; ++r) {
    for (int col = c0; col <= c1; ++col) {
      const cv::Point2f q = project(col, r);
      const float spacing =
          static_cast<float>(std::min(cv::norm(project(col + 1, r) - q), cv::norm(project(col, r + 1) - q)));
      const int b = nearest(q, static_cast<float>(o.match_tolerance) * spacing);
      if (b >= 0) assign(r * o.cols + col, b);
    }
  }
  // Grow: predict an unmatched dot by linear extrapolation from matched neighbours in each of
  // the 4 grid directions (and interpolation between two), accept the nearest blob close to it.
  bool grew = true;
  while (grew) {
    grew = false;
    for (int id = 0; id < n; ++id) {
      if (match[static_cast<std::size_t>(id)] >= 0) continue;
      const int r = id / o.cols, col = id % o.cols;
      auto ok = [&](int rr, int cc) {
        return rr >= 0 && rr < o.rows && cc >= 0 && cc < o.cols &&
               match[static_cast<std::size_t>(rr * o.cols + cc)] >= 0;
      };
      auto at = [&](int rr, int cc) { return pos[static_cast<std::size_t>(rr * o.cols + cc)]; };
      cv::Point2f sum(0, 0);
      float spacing = 0;
      int votes = 0;
      const int dirs[4][2] = {{0, 1}, {0, -1}, {1, 0}, {-1, 0}};
      for (const auto& dv : dirs) {
        const int r1n = r + dv[0], c1n = col + dv[1], r2n = r + 2 * dv[0], c2n = col + 2 * dv[1];
        if (ok(r1n, c1n) && ok(r2n, c2n)) {
          sum += 2 * at(r1n, c1n) - at(r2n, c2n);
          spacing += static_cast<float>(cv::norm(at(r1n, c1n) - at(r2n, c2n)));
          ++votes;
        }
      }
      if (votes == 0) continue;
      const cv::Point2f q = sum / static_cast<float>(votes);
      const int b = nearest(q, static_cast<float>(o.match_tolerance) * spacing / static_cast<float>(votes));
      if (b >= 0) {
        assign(id, b);
        grew = true;
      }
    }
  }
  for (int id = 0; id < n; ++id) {
    if (match[static_cast<std::size_t>(id)] < 0) continue;
    d.ids.push_back(id);
    d.image.push_back(pos[static_cast<std::size_t>(id)]);
    d.object.push_back(dotgrid_model_point(id, o));
  }
  if (static_cast<int>(d.ids.size()) < o.min_dots) {
    d.reason = "only " + std::to_string(d.ids.size()) + " dots indexed (min_dots = " + std::to_string(o.min_dots) + ")";
    return d;
  }
  d.found = true;
  return d;
}

void common_dots(const DotGridDetection& left, const DotGridDetection& right, std::vector<cv::Point3f>& object,
                 std::vector<cv::Point2f>& left_points, std::vector<cv::Point2f>& right_points) {
  object.clear();
  left_points.clear();
  right_points.clear();
  std::map<int, std::size_t> in_right;
  for (std::size_t i = 0; i < right.ids.size(); ++i) in_right[right.ids[i]] = i;
  for (std::size_t i = 0; i < left.ids.size(); ++i) {
    const auto it = in_right.find(left.ids[i]);
    if (it == in_right.end()) continue;
    object.push_back(left.object[i]);
    left_points.push_back(left.image[i]);
    right_points.push_back(right.image[it->second]);
  }
}

}  // namespace mspipe::calibration
