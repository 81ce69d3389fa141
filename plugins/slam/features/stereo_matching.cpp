#include "features/stereo_matching.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "features/orb_extractor.hpp"

namespace mspipe::slam {

std::string StereoMatchingOptions::validate() const {
  std::ostringstream why;
  if (max_descriptor_distance < 0 || max_descriptor_distance > 256)
    why << "max_descriptor_distance = " << max_descriptor_distance << " must be in [0, 256]";
  else if (patch_radius < 1 || patch_radius > 20)
    why << "patch_radius = " << patch_radius << " must be in [1, 20]";
  else if (search_radius < 2 || search_radius > 20)
    why << "search_radius = " << search_radius << " must be in [2, 20]";
  else if (!(outlier_factor > 0))
    why << "outlier_factor = " << outlier_factor << " must be > 0";
  return why.str();
}

namespace {

// Pyramid images built on demand at the extractor's scales (same resize as
// the extractor's levels, so patches line up with the keypoints' levels).
class LevelImages {
 public:
  LevelImages(const cv::Mat& image, const std::vector<float>& scales) : scales_(scales), levels_(scales.size()) {
    levels_[0] = image;
  }
  const cv::Mat& at(int level) {
    cv::Mat& m = levels_[static_cast<std::size_t>(level)];
    if (m.empty()) {
      const cv::Mat& base = levels_[0];
      const float s = scales_[static_cast<std::size_t>(level)];
      const cv::Size size(static_cast<int>(std::lround(base.cols / s)), static_cast<int>(std::lround(base.rows / s)));
      cv::resize(base, m, size, 0, 0, cv::INTER_LINEAR);
    }
    return m;
  }

 private:
  std::vector<float> scales_;
  std::vector<cv::Mat> levels_;
};

// Sum of absolute differences of two (2w+1)^2 patches, each taken relative
// to its centre intensity (robust to a brightness offset between cameras).
int patch_sad(const cv::Mat& a, int ax, int ay, const cv::Mat& b, int bx, int by, int w) {
  const int ca = a.at<std::uint8_t>(ay, ax), cb = b.at<std::uint8_t>(by, bx);
  int sum = 0;
  for (int dy = -w; dy <= w; ++dy) {
    const std::uint8_t* ra = a.ptr<std::uint8_t>(ay + dy) + ax;
    const std::uint8_t* rb = b.ptr<std::uint8_t>(by + dy) + bx;
    for (int dx = -w; dx <= w; ++dx) sum += std::abs((ra[dx] - ca) - (rb[dx] - cb));
  }
  return sum;
}

}  // namespace

StereoMatches match_stereo(const cv::Mat& left, const cv::Mat& right, const std::vector<cv::KeyPoint>& left_keys,
                           const cv::Mat& left_descriptors, const std::vector<cv::KeyPoint>& right_keys,
                           const cv::Mat& right_descriptors, const std::vector<float>& scale_factors, double fx,
                           double bf, const StereoMatchingOptions& options) {
  if (left.type() != CV_8UC1 || right.type() != CV_8UC1 || left.size() != right.size())
    throw std::invalid_argument("match_stereo: left and right must be CV_8UC1 images of the same size");
  if (scale_factors.empty()) throw std::invalid_argument("match_stereo: no scale factors");
  const std::size_t n = left_keys.size();
  StereoMatches out;
  out.right_u.assign(n, -1.0f);
  out.depth.assign(n, -1.0f);
  if (n == 0 || right_keys.empty() || !(bf > 0)) return out;

  // Right keypoints indexed by the rows they may match (+- 2 x their scale).
  const int rows = left.rows;
  std::vector<std::vector<int>> row_index(static_cast<std::size_t>(rows));
  for (std::size_t j = 0; j < right_keys.size(); ++j) {
    const float y = right_keys[j].pt.y;
    const float r = 2.0f * scale_factors[static_cast<std::size_t>(right_keys[j].octave)];
    const int lo = std::max(0, static_cast<int>(std::floor(y - r)));
    const int hi = std::min(rows - 1, static_cast<int>(std::ceil(y + r)));
    for (int yi = lo; yi <= hi; ++yi) row_index[static_cast<std::size_t>(yi)].push_back(static_cast<int>(j));
  }

  const double min_disparity = 0.0, max_disparity = fx;  // depth >= one baseline
  const int w = options.patch_radius, L = options.search_radius;
  LevelImages left_levels(left, scale_factors), right_levels(right, scale_factors);
  std::vector<std::pair<int, int>> sad_of_match;  // (SAD, left index)
  sad_of_match.reserve(n);
  std::vector<int> costs(static_cast<std::size_t>(2 * L + 1));

  for (std::size_t i = 0; i < n; ++i) {
    const cv::KeyPoint& kl = left_keys[i];
    const int level = kl.octave;
    const float vl = kl.pt.y, ul = kl.pt.x;
    const int row = static_cast<int>(std::lround(vl));
    if (row < 0 || row >= rows) continue;
    const std::vector<int>& candidates = row_index[static_cast<std::size_t>(row)];
    if (candidates.empty()) continue;
    const double min_u = ul - max_disparity, max_u = ul - min_disparity;
    if (max_u < 0) continue;

    int best_distance = std::numeric_limits<int>::max();
    int best = -1;
    const cv::Mat dl = left_descriptors.row(static_cast<int>(i));
    for (int j : candidates) {
      const cv::KeyPoint& kr = right_keys[static_cast<std::size_t>(j)];
      if (kr.octave < level - 1 || kr.octave > level + 1) continue;
      if (kr.pt.x < min_u || kr.pt.x > max_u) continue;
      const int d = descriptor_distance(dl, right_descriptors.row(j));
      if (d < best_distance) {
        best_distance = d;
        best = j;
      }
    }
    if (best < 0 || best_distance >= options.max_descriptor_distance) continue;

    // Sub-pixel refinement by patch correlation at the keypoint's level.
    const float inv_scale = 1.0f / scale_factors[static_cast<std::size_t>(level)];
    const cv::Mat& il = left_levels.at(level);
    const cv::Mat& ir = right_levels.at(level);
    const int sul = static_cast<int>(std::lround(ul * inv_scale));
    const int svl = static_cast<int>(std::lround(vl * inv_scale));
    const int sur0 = static_cast<int>(std::lround(right_keys[static_cast<std::size_t>(best)].pt.x * inv_scale));
    if (svl - w < 0 || svl + w >= il.rows || sul - w < 0 || sul + w >= il.cols) continue;
    if (sur0 - L - w < 0 || sur0 + L + w >= ir.cols) continue;
    int best_cost = std::numeric_limits<int>::max(), best_inc = 0;
    for (int inc = -L; inc <= L; ++inc) {
      const int c = patch_sad(il, sul, svl, ir, sur0 + inc, svl, w);
      costs[static_cast<std::size_t>(inc + L)] = c;
      if (c < best_cost) {
        best_cost = c;
        best_inc = inc;
      }
    }
    if (best_inc == -L || best_inc == L) continue;  // minimum at the border: no parabola
    const double c1 = costs[static_cast<std::size_t>(best_inc + L - 1)];
    const double c2 = costs[static_cast<std::size_t>(best_inc + L)];
    const double c3 = costs[static_cast<std::size_t>(best_inc + L + 1)];
    const double denominator = 2.0 * (c1 + c3 - 2.0 * c2);
    const double delta = denominator != 0.0 ? (c1 - c3) / denominator : 0.0;
    if (delta < -1.0 || delta > 1.0) continue;
    double ur = scale_factors[static_cast<std::size_t>(level)] * (sur0 + best_inc + delta);
    double disparity = ul - ur;
    if (disparity < min_disparity || disparity >= max_disparity) continue;
    if (disparity <= 0) {
      disparity = 0.01;
      ur = ul - 0.01;
    }
    out.depth[i] = static_cast<float>(bf / disparity);
    out.right_u[i] = static_cast<float>(ur);
    sad_of_match.emplace_back(best_cost, static_cast<int>(i));
  }

  // Drop matches whose correlation cost is far above the median.
  if (!sad_of_match.empty()) {
    std::vector<int> sorted;
    sorted.reserve(sad_of_match.size());
    for (const auto& [cost, i] : sad_of_match) sorted.push_back(cost);
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double threshold = options.outlier_factor * sorted[sorted.size() / 2];
    for (const auto& [cost, i] : sad_of_match) {
      if (cost > threshold) {
        out.right_u[static_cast<std::size_t>(i)] = -1.0f;
        out.depth[static_cast<std::size_t>(i)] = -1.0f;
      } else {
        ++out.matched;
      }
    }
  }
  return out;
}

StereoMatches depth_to_stereo(const cv::Mat& depth, const std::vector<cv::KeyPoint>& keys,
                              const std::vector<cv::KeyPoint>& keys_un, double bf) {
  if (depth.type() != CV_32FC1) throw std::invalid_argument("depth_to_stereo: depth must be CV_32FC1 (m)");
  StereoMatches out;
  out.right_u.assign(keys.size(), -1.0f);
  out.depth.assign(keys.size(), -1.0f);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const int x = static_cast<int>(std::lround(keys[i].pt.x));
    const int y = static_cast<int>(std::lround(keys[i].pt.y));
    if (x < 0 || y < 0 || x >= depth.cols || y >= depth.rows) continue;
    const float d = depth.at<float>(y, x);
    if (!(d > 0) || !std::isfinite(d)) continue;
    out.depth[i] = d;
    out.right_u[i] = static_cast<float>(keys_un[i].pt.x - bf / d);
    ++out.matched;
  }
  return out;
}

}  // namespace mspipe::slam
