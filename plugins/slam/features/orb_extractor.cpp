#include "features/orb_extractor.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <stdexcept>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "features/hamming.hpp"

namespace mspipe::slam {
namespace {

constexpr int kPatchSize = 31;  // rBRIEF patch diameter (OpenCV's learned pattern is for 31)
constexpr int kHalfPatch = 15;  // radius of the intensity-centroid patch
// Keypoints keep this distance from each level's edge: the orientation patch
// (radius 15) then lies inside the level; the rotated descriptor patch (up to
// 15 * sqrt 2 = 22 px) may reach into OpenCV's reflected border, as in ORB-SLAM.
constexpr int kBorder = 16;

struct Candidate {
  float x, y;  // level pixels
  float response;
  int cell;
  bool weak;    // found by the fallback threshold
  bool masked;  // on a pixel the mask excludes
};

// Per row v of the circular patch, the largest |u| inside it. The disc
// u^2 + v^2 <= r(r + 1) is symmetric in u and v, so the patch is the same
// under 90-degree rotations, which keeps orientation estimates consistent.
const std::array<int, kHalfPatch + 1>& patch_extent() {
  static const std::array<int, kHalfPatch + 1> extent = [] {
    std::array<int, kHalfPatch + 1> e{};
    const int limit = kHalfPatch * (kHalfPatch + 1);
    for (int v = 0; v <= kHalfPatch; ++v) {
      int u = 0;
      while ((u + 1) * (u + 1) + v * v <= limit) ++u;
      e[v] = u;
    }
    return e;
  }();
  return extent;
}

// Orientation by the intensity centroid (Rosin): the angle of the vector from
// the patch centre to its centroid of intensity, in degrees [0, 360).
float intensity_centroid_angle(const cv::Mat& level, int x, int y) {
  const auto& extent = patch_extent();
  const std::uint8_t* centre = level.ptr<std::uint8_t>(y) + x;
  const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(level.step1());
  int m10 = 0, m01 = 0;
  for (int u = -kHalfPatch; u <= kHalfPatch; ++u) m10 += u * centre[u];
  for (int v = 1; v <= kHalfPatch; ++v) {
    const std::uint8_t* below = centre + v * step;
    const std::uint8_t* above = centre - v * step;
    int row_difference = 0;
    for (int u = -extent[v]; u <= extent[v]; ++u) {
      const int b = below[u], a = above[u];
      row_difference += b - a;
      m10 += u * (b + a);
    }
    m01 += v * row_difference;
  }
  return cv::fastAtan2(static_cast<float>(m01), static_cast<float>(m10));
}

// FAST in cells, as ORB-SLAM: a cell keeps the corners passing the first
// threshold, or, when it has none, those of a second FAST run at the fallback
// threshold inside it. The first run covers the whole level at once (the
// same corners as per-cell runs, without the per-call overhead); the
// fallback runs only where it is needed.
class LevelCells {
 public:
  LevelCells(const cv::Size& level, int cell_size) {
    const int width = level.width - 2 * kBorder, height = level.height - 2 * kBorder;
    cols_ = std::max(1, width / cell_size);
    rows_ = std::max(1, height / cell_size);
    for (int c = 0; c <= cols_; ++c) x_.push_back(kBorder + c * width / cols_);
    for (int r = 0; r <= rows_; ++r) y_.push_back(kBorder + r * height / rows_);
    col_of_.assign(static_cast<std::size_t>(level.width), -1);
    row_of_.assign(static_cast<std::size_t>(level.height), -1);
    for (int c = 0; c < cols_; ++c)
      for (int x = x_[c]; x < x_[c + 1]; ++x) col_of_[x] = c;
    for (int r = 0; r < rows_; ++r)
      for (int y = y_[r]; y < y_[r + 1]; ++y) row_of_[y] = r;
  }

  int count() const { return cols_ * rows_; }
  int cols() const { return cols_; }
  int rows() const { return rows_; }
  /// The cell of a level pixel, -1 outside the detection area.
  int cell_of(float x, float y) const {
    const int c = col_of_[static_cast<std::size_t>(x)], r = row_of_[static_cast<std::size_t>(y)];
    return c < 0 || r < 0 ? -1 : r * cols_ + c;
  }
  cv::Rect bounds(int cell) const {
    const int c = cell % cols_, r = cell / cols_;
    return {x_[c], y_[r], x_[c + 1] - x_[c], y_[r + 1] - y_[r]};
  }

 private:
  int cols_ = 1, rows_ = 1;
  std::vector<int> x_, y_, col_of_, row_of_;
};

// The candidates one run distributes: per cell the strong corners, or the
// weak ones where the cell has no strong corner. `use_mask`: the masked
// corners do not exist (the extraction); otherwise they count (the reference
// run that tells how many features the mask removed).
std::vector<int> select_candidates(const std::vector<Candidate>& candidates, const std::vector<int>& strong_per_cell,
                                   bool use_mask) {
  std::vector<int> selected;
  selected.reserve(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const Candidate& c = candidates[i];
    if (use_mask && c.masked) continue;
    if (c.weak == (strong_per_cell[c.cell] == 0)) selected.push_back(static_cast<int>(i));
  }
  return selected;
}

// The quadtree distribution: split the detection area into nodes until there
// are `target` nodes holding candidates (or no node can be split), then keep
// the strongest candidate of each node. Nodes are ranges of one index buffer,
// partitioned in place.
class Quadtree {
 public:
  Quadtree(const std::vector<Candidate>& candidates, std::vector<int> indexes)
      : candidates_(candidates), buffer_(std::move(indexes)) {}

  std::vector<int> distribute(const cv::Rect2f& area, int target) {
    if (buffer_.empty() || target <= 0) return {};
    // Root nodes roughly square: as many across as the area's aspect ratio.
    const int roots = std::max(1, static_cast<int>(std::lround(area.width / area.height)));
    const float root_w = area.width / roots;
    // Bucket the candidates by root node (a counting sort keeps it linear).
    std::vector<std::size_t> begin(static_cast<std::size_t>(roots) + 1, 0);
    auto root_of = [&](int i) { return std::min(roots - 1, static_cast<int>((candidates_[i].x - area.x) / root_w)); };
    if (roots > 1) {
      for (int i : buffer_) ++begin[static_cast<std::size_t>(root_of(i)) + 1];
      for (int r = 0; r < roots; ++r) begin[r + 1] += begin[r];
      std::vector<int> sorted(buffer_.size());
      std::vector<std::size_t> next(begin.begin(), begin.end() - 1);
      for (int i : buffer_) sorted[next[static_cast<std::size_t>(root_of(i))]++] = i;
      buffer_.swap(sorted);
    } else {
      begin[1] = buffer_.size();
    }
    for (int r = 0; r < roots; ++r) {
      const float x1 = r + 1 == roots ? area.x + area.width : area.x + (r + 1) * root_w;
      if (begin[r + 1] > begin[r])
        nodes_.push_back({area.x + r * root_w, area.y, x1, area.y + area.height, begin[r], begin[r + 1]});
    }

    while (static_cast<int>(nodes_.size()) < target) {
      std::vector<std::size_t> splittable;
      for (std::size_t i = 0; i < nodes_.size(); ++i)
        if (can_split(nodes_[i])) splittable.push_back(i);
      if (splittable.empty()) break;
      if (static_cast<int>(nodes_.size() + 3 * splittable.size()) <= target) {
        std::vector<Node> next;
        next.reserve(nodes_.size() + 3 * splittable.size());
        std::size_t s = 0;
        for (std::size_t i = 0; i < nodes_.size(); ++i) {
          if (s < splittable.size() && splittable[s] == i) {
            split(nodes_[i], next);
            ++s;
          } else {
            next.push_back(nodes_[i]);
          }
        }
        nodes_.swap(next);
        continue;
      }
      // The last round would overshoot: split the most crowded nodes first
      // until the target is reached.
      std::stable_sort(splittable.begin(), splittable.end(),
                       [&](std::size_t a, std::size_t b) { return nodes_[a].size() > nodes_[b].size(); });
      std::vector<std::uint8_t> replaced(nodes_.size(), 0);
      std::vector<Node> children;
      std::size_t count = nodes_.size();
      for (std::size_t i : splittable) {
        if (static_cast<int>(count) >= target) break;
        const std::size_t before = children.size();
        split(nodes_[i], children);
        replaced[i] = 1;
        count += children.size() - before - 1;
      }
      std::vector<Node> next;
      next.reserve(count);
      for (std::size_t i = 0; i < nodes_.size(); ++i)
        if (!replaced[i]) next.push_back(nodes_[i]);
      next.insert(next.end(), children.begin(), children.end());
      nodes_.swap(next);
      break;
    }

    std::vector<int> best;
    best.reserve(nodes_.size());
    for (const Node& n : nodes_) {
      int b = buffer_[n.begin];
      for (std::size_t i = n.begin + 1; i < n.end; ++i) {
        const int c = buffer_[i];
        if (candidates_[c].response > candidates_[b].response ||
            (candidates_[c].response == candidates_[b].response && c < b))
          b = c;
      }
      best.push_back(b);
    }
    if (static_cast<int>(best.size()) > target) {  // a split can add up to three nodes too many
      std::stable_sort(best.begin(), best.end(),
                       [&](int a, int b) { return candidates_[a].response > candidates_[b].response; });
      best.resize(static_cast<std::size_t>(target));
    }
    std::sort(best.begin(), best.end());
    return best;
  }

 private:
  struct Node {
    float x0, y0, x1, y1;
    std::size_t begin, end;
    std::size_t size() const { return end - begin; }
  };

  // Candidates have integer positions and are distinct after non-maximum
  // suppression, so a node narrower than a pixel cannot hold two.
  static bool can_split(const Node& n) { return n.size() > 1 && (n.x1 - n.x0 >= 1.0f || n.y1 - n.y0 >= 1.0f); }

  void split(const Node& n, std::vector<Node>& out) {
    const float mx = 0.5f * (n.x0 + n.x1), my = 0.5f * (n.y0 + n.y1);
    auto first = buffer_.begin() + static_cast<std::ptrdiff_t>(n.begin);
    auto last = buffer_.begin() + static_cast<std::ptrdiff_t>(n.end);
    auto left = [&](int i) { return candidates_[i].x < mx; };
    auto top = [&](int i) { return candidates_[i].y < my; };
    auto mid_x = std::partition(first, last, left);
    auto mid_l = std::partition(first, mid_x, top);
    auto mid_r = std::partition(mid_x, last, top);
    auto offset = [&](std::vector<int>::iterator it) { return static_cast<std::size_t>(it - buffer_.begin()); };
    const Node children[4] = {{n.x0, n.y0, mx, my, offset(first), offset(mid_l)},
                              {n.x0, my, mx, n.y1, offset(mid_l), offset(mid_x)},
                              {mx, n.y0, n.x1, my, offset(mid_x), offset(mid_r)},
                              {mx, my, n.x1, n.y1, offset(mid_r), offset(last)}};
    for (const Node& c : children)
      if (c.size() > 0) out.push_back(c);
  }

  const std::vector<Candidate>& candidates_;
  std::vector<int> buffer_;
  std::vector<Node> nodes_;
};

struct LevelFeatures {
  std::vector<cv::KeyPoint> keys;  // level pixels, octave 0 (as OpenCV's descriptor code wants them)
  cv::Mat descriptors;
  int rejected = 0;
};

// Detection, distribution, orientation and descriptors on one pyramid level.
// `scale` maps level pixels to the image (and mask) pixels.
void extract_level(const cv::Mat& level, float scale, const cv::Mat& mask, int target_count,
                   const OrbExtractorOptions& options, LevelFeatures& result) {
  const bool masked = !mask.empty();
  auto is_masked = [&](float x, float y) {
    if (!masked) return false;
    const int u = std::min(mask.cols - 1, static_cast<int>(std::lround(x * scale)));
    const int v = std::min(mask.rows - 1, static_cast<int>(std::lround(y * scale)));
    return mask.at<std::uint8_t>(v, u) != 0;
  };
  std::vector<cv::KeyPoint> corners;
  std::vector<Candidate> candidates;
  const LevelCells cells(level.size(), options.cell_size);
  cv::FAST(level, corners, options.fast_threshold, true);
  std::vector<int> strong_all(static_cast<std::size_t>(cells.count()), 0), strong_free(strong_all);
  for (const cv::KeyPoint& k : corners) {
    const int cell = cells.cell_of(k.pt.x, k.pt.y);
    if (cell < 0) continue;
    const bool m = is_masked(k.pt.x, k.pt.y);
    candidates.push_back({k.pt.x, k.pt.y, k.response, cell, false, m});
    ++strong_all[cell];
    if (!m) ++strong_free[cell];
  }
  // The fallback FAST runs over each horizontal run of cells that need it
  // (fewer calls than one per cell). Cells without any strong corner come
  // first, on their own: their weak corners are then the same with and
  // without a mask, which keeps the count of masked features exact. Then
  // the cells whose strong corners are all masked.
  auto fallback = [&](const std::function<bool(int)>& needs) {
    for (int row = 0; row < cells.rows(); ++row) {
      for (int col = 0; col < cells.cols(); ++col) {
        if (!needs(row * cells.cols() + col)) continue;
        int end = col + 1;
        while (end < cells.cols() && needs(row * cells.cols() + end)) ++end;
        const cv::Rect first = cells.bounds(row * cells.cols() + col);
        const cv::Rect last = cells.bounds(row * cells.cols() + end - 1);
        const cv::Rect inner(first.x, first.y, last.x + last.width - first.x, first.height);
        // FAST ignores 3 px at the edge of what it is given: widen the run by that.
        const cv::Rect outer = cv::Rect(inner.x - 3, inner.y - 3, inner.width + 6, inner.height + 6) &
                               cv::Rect(0, 0, level.cols, level.rows);
        corners.clear();
        cv::FAST(level(outer), corners, options.min_fast_threshold, true);
        for (const cv::KeyPoint& k : corners) {
          const float x = k.pt.x + static_cast<float>(outer.x), y = k.pt.y + static_cast<float>(outer.y);
          if (!inner.contains(cv::Point(static_cast<int>(x), static_cast<int>(y)))) continue;
          candidates.push_back({x, y, k.response, cells.cell_of(x, y), true, is_masked(x, y)});
        }
        col = end;
      }
    }
  };
  fallback([&](int cell) { return strong_all[cell] == 0; });
  if (masked) fallback([&](int cell) { return strong_all[cell] > 0 && strong_free[cell] == 0; });

  const cv::Rect2f area(kBorder, kBorder, static_cast<float>(level.cols - 2 * kBorder),
                        static_cast<float>(level.rows - 2 * kBorder));
  if (masked) {
    // What this level would have kept without the mask: those under it are
    // the features the mask removed.
    Quadtree reference(candidates, select_candidates(candidates, strong_all, false));
    for (int c : reference.distribute(area, target_count))
      if (candidates[c].masked) ++result.rejected;
  }
  Quadtree tree(candidates, select_candidates(candidates, masked ? strong_free : strong_all, true));
  for (int c : tree.distribute(area, target_count)) {
    const Candidate& k = candidates[c];
    cv::KeyPoint kp(k.x, k.y, static_cast<float>(kPatchSize), 0.0f, k.response, 0);
    kp.angle = intensity_centroid_angle(level, static_cast<int>(k.x), static_cast<int>(k.y));
    result.keys.push_back(kp);
  }
  if (result.keys.empty()) return;
  // rBRIEF by OpenCV's ORB on our level (it blurs the level with a 7x7
  // sigma-2 Gaussian and steers its learned 256-pair pattern by each
  // keypoint's angle). No keypoint is near enough to the edge to be dropped.
  const cv::Ptr<cv::ORB> brief = cv::ORB::create(static_cast<int>(result.keys.size()), 1.2f, 1, kBorder - 1, 0, 2,
                                                 cv::ORB::FAST_SCORE, kPatchSize, options.fast_threshold);
  const std::size_t n = result.keys.size();
  brief->compute(level, result.keys, result.descriptors);
  if (result.keys.size() != n || result.descriptors.rows != static_cast<int>(n) || result.descriptors.cols != 32)
    throw std::logic_error("OrbExtractor: OpenCV dropped keypoints while computing descriptors");
}

}  // namespace

std::string OrbExtractorOptions::validate() const {
  auto bad = [](const char* field, double value, const char* bound) {
    std::string v = std::to_string(value);
    v.erase(v.find_last_not_of('0') + 1);
    if (!v.empty() && v.back() == '.') v.pop_back();
    return std::string(field) + " = " + v + ": " + bound;
  };
  if (num_features <= 0) return bad("num_features", num_features, "must be > 0");
  if (!(scale_factor > 1.0)) return bad("scale_factor", scale_factor, "must be > 1");
  if (num_levels < 1 || num_levels > 32) return bad("num_levels", num_levels, "must be in [1, 32]");
  if (fast_threshold < 1 || fast_threshold > 254) return bad("fast_threshold", fast_threshold, "must be in [1, 254]");
  if (min_fast_threshold < 1 || min_fast_threshold > fast_threshold)
    return bad("min_fast_threshold", min_fast_threshold, "must be in [1, fast_threshold]");
  if (cell_size < 8) return bad("cell_size", cell_size, "must be >= 8");
  return {};
}

OrbExtractor::OrbExtractor(const OrbExtractorOptions& options) : options_(options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument("OrbExtractorOptions: " + problem);
  const int levels = options.num_levels;
  scale_factors_.resize(levels);
  level_sigma2_.resize(levels);
  inv_level_sigma2_.resize(levels);
  for (int l = 0; l < levels; ++l) {
    scale_factors_[l] = static_cast<float>(std::pow(options.scale_factor, l));
    level_sigma2_[l] = scale_factors_[l] * scale_factors_[l];
    inv_level_sigma2_[l] = 1.0f / level_sigma2_[l];
  }
  // Features per level in geometric proportion to the level's area scale
  // (1/factor per level, as ORB-SLAM), the remainder to the last level.
  features_per_level_.assign(levels, 0);
  const double f = 1.0 / options.scale_factor;
  double per_level = options.num_features * (1.0 - f) / (1.0 - std::pow(f, levels));
  int assigned = 0;
  for (int l = 0; l + 1 < levels; ++l) {
    features_per_level_[l] = std::min(options.num_features - assigned, static_cast<int>(std::lround(per_level)));
    assigned += features_per_level_[l];
    per_level *= f;
  }
  features_per_level_[levels - 1] = std::max(0, options.num_features - assigned);
}

OrbFeatures OrbExtractor::extract(const cv::Mat& grey, const cv::Mat& mask) const {
  if (grey.empty()) throw std::invalid_argument("OrbExtractor::extract: empty image");
  if (grey.type() != CV_8UC1)
    throw std::invalid_argument("OrbExtractor::extract: image type " + cv::typeToString(grey.type()) +
                                ", expected CV_8UC1 (grey)");
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != grey.size())) {
    throw std::invalid_argument("OrbExtractor::extract: mask " + std::to_string(mask.cols) + "x" +
                                std::to_string(mask.rows) + " " + cv::typeToString(mask.type()) + ", expected " +
                                std::to_string(grey.cols) + "x" + std::to_string(grey.rows) + " CV_8UC1");
  }

  // The pyramid's buffers are kept per thread: fresh ones cost page faults
  // on every call (a third of the extraction time on this project's
  // machine), and a thread-local workspace keeps extract() safe to call from
  // several threads at once.
  thread_local std::vector<cv::Mat> workspace;
  const auto levels = static_cast<std::size_t>(options_.num_levels);
  if (workspace.size() < levels) workspace.resize(levels);
  std::vector<cv::Mat> pyramid;
  pyramid.reserve(levels);
  // A view into a larger image is copied: OpenCV's border handling (blur,
  // descriptor border) would otherwise read the pixels around the view, and
  // the features would depend on more than the image given.
  pyramid.push_back(grey.isSubmatrix() ? grey.clone() : grey);
  for (std::size_t l = 1; l < levels; ++l) {
    const float inv = 1.0f / scale_factors_[l];
    const cv::Size size(static_cast<int>(std::lround(grey.cols * inv)), static_cast<int>(std::lround(grey.rows * inv)));
    if (size.width <= 2 * kBorder || size.height <= 2 * kBorder) break;  // too small for any feature
    cv::resize(pyramid.back(), workspace[l], size, 0, 0, cv::INTER_LINEAR);
    pyramid.push_back(workspace[l]);
  }
  if (grey.cols <= 2 * kBorder || grey.rows <= 2 * kBorder) pyramid.clear();

  // The levels are independent: with `parallel`, OpenCV's thread pool runs
  // them concurrently (same results, the outputs are joined in level order).
  std::vector<LevelFeatures> per_level(pyramid.size());
  auto run = [&](const cv::Range& range) {
    for (int l = range.start; l < range.end; ++l)
      extract_level(pyramid[l], scale_factors_[l], mask, features_per_level_[l], options_, per_level[l]);
  };
  if (options_.parallel && pyramid.size() > 1) {
    cv::parallel_for_(cv::Range(0, static_cast<int>(pyramid.size())), run);
  } else {
    run(cv::Range(0, static_cast<int>(pyramid.size())));
  }

  OrbFeatures out;
  std::size_t total = 0;
  for (const LevelFeatures& f : per_level) {
    total += f.keys.size();
    out.rejected_by_mask += f.rejected;
  }
  out.keypoints.reserve(total);
  out.descriptors.create(static_cast<int>(total), 32, CV_8U);
  int row = 0;
  for (std::size_t l = 0; l < per_level.size(); ++l) {
    const LevelFeatures& f = per_level[l];
    if (f.keys.empty()) continue;
    f.descriptors.copyTo(out.descriptors.rowRange(row, row + f.descriptors.rows));
    row += f.descriptors.rows;
    const float scale = scale_factors_[l];
    for (cv::KeyPoint k : f.keys) {
      k.pt *= scale;
      k.size = kPatchSize * scale;
      k.octave = static_cast<int>(l);
      out.keypoints.push_back(k);
    }
  }
  return out;
}

int descriptor_distance(const cv::Mat& a, const cv::Mat& b) {
  if (a.depth() != CV_8U || b.depth() != CV_8U || a.cols * a.channels() < 32 || b.cols * b.channels() < 32 ||
      a.rows < 1 || b.rows < 1)
    throw std::invalid_argument("descriptor_distance: expected rows of 32 CV_8U bytes");
  return hamming_256(a.ptr<std::uint8_t>(0), b.ptr<std::uint8_t>(0));
}

}  // namespace mspipe::slam
