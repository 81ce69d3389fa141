#include "dynamic/appearance_filter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace mspipe::slam {

std::string AppearanceOptions::validate() const {
  if (!(correlation_threshold >= -1 && correlation_threshold <= 1))
    return "correlation_threshold = " + format_option(correlation_threshold) + " is outside [-1, 1]";
  if (histogram_bins < 2 || histogram_bins > 256)
    return "histogram_bins = " + std::to_string(histogram_bins) + " is outside [2, 256]";
  if (max_references < 1) return "max_references = " + std::to_string(max_references) + " is below the minimum 1";
  if (patch_radius < 1 || patch_radius > 15)
    return "patch_radius = " + std::to_string(patch_radius) + " is outside [1, 15]";
  if (search_radius < 0 || search_radius > 8)
    return "search_radius = " + std::to_string(search_radius) + " is outside [0, 8]";
  if (!(max_difference > 0)) return "max_difference = " + format_option(max_difference) + " must be > 0";
  if (!(min_contrast > 0)) return "min_contrast = " + format_option(min_contrast) + " must be > 0";
  return pose.validate();
}

namespace {
cv::Mat grey_histogram(const cv::Mat& grey, int bins) {
  const int channels[] = {0};
  const int sizes[] = {bins};
  const float range[] = {0.f, 256.f};
  const float* ranges[] = {range};
  cv::Mat hist;
  cv::calcHist(&grey, 1, channels, cv::Mat(), hist, 1, sizes, ranges);
  return hist;
}
}  // namespace

double histogram_correlation(const cv::Mat& a, const cv::Mat& b, int bins) {
  if (a.type() != CV_8UC1 || b.type() != CV_8UC1 || a.empty() || b.empty())
    throw std::invalid_argument("histogram_correlation: both images must be non-empty CV_8UC1");
  return cv::compareHist(grey_histogram(a, bins), grey_histogram(b, bins), cv::HISTCMP_CORREL);
}

namespace {

// Bilinear sample at (x, y); callers keep the 2x2 neighbourhood inside the image.
inline float bilinear(const cv::Mat& img, float x, float y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);  // x, y >= 0: truncation is floor
  const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
  const std::uint8_t* r0 = img.ptr<std::uint8_t>(y0) + x0;
  const std::uint8_t* r1 = r0 + img.step[0];
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

// Whether every point c + M [u v]^T, |u|, |v| <= h, lies where bilinear() may read.
bool window_inside(const cv::Mat& img, const Eigen::Vector2d& c, const Eigen::Matrix2d& M, int h) {
  for (int su : {-1, 1})
    for (int sv : {-1, 1}) {
      const Eigen::Vector2d q = c + M * Eigen::Vector2d(su * h, sv * h);
      if (!(q.x() >= 0 && q.y() >= 0 && q.x() < img.cols - 1 && q.y() < img.rows - 1)) return false;
    }
  return true;
}

// The shifts of [-s, s]^2, nearest first (ties in row order), for s in [0, 8].
const std::vector<std::pair<int, int>>& shifts_nearest_first(int s) {
  static const auto table = [] {
    std::array<std::vector<std::pair<int, int>>, 9> t;
    for (int r = 0; r <= 8; ++r) {
      for (int dv = -r; dv <= r; ++dv)
        for (int du = -r; du <= r; ++du) t[static_cast<std::size_t>(r)].emplace_back(du, dv);
      std::stable_sort(t[static_cast<std::size_t>(r)].begin(), t[static_cast<std::size_t>(r)].end(),
                       [](const auto& a, const auto& b) {
                         return a.first * a.first + a.second * a.second < b.first * b.first + b.second * b.second;
                       });
    }
    return t;
  }();
  return table[static_cast<std::size_t>(s)];
}

// The current image warped into the keyframe patch's frame: rows and columns
// [lo, hi] of the (2w+1)^2 window centred on p_current, into `window` (row stride 2w+1).
void sample_warped(const cv::Mat& current, const Eigen::Vector2d& p_current, const Eigen::Matrix2d& A, int w, int lo,
                   int hi, float* window) {
  const int m = 2 * w + 1;
  const float a00 = static_cast<float>(A(0, 0)), a10 = static_cast<float>(A(1, 0));
  const float a01 = static_cast<float>(A(0, 1)), a11 = static_cast<float>(A(1, 1));
  for (int v = lo; v <= hi; ++v) {
    float x = static_cast<float>(p_current.x()) + a01 * static_cast<float>(v) + a00 * static_cast<float>(lo);
    float y = static_cast<float>(p_current.y()) + a11 * static_cast<float>(v) + a10 * static_cast<float>(lo);
    float* row = window + (v + w) * m + w;
    for (int u = lo; u <= hi; ++u, x += a00, y += a10) row[u] = bilinear(current, x, y);
  }
}

}  // namespace

double patch_difference(const cv::Mat& reference, const Eigen::Vector2d& p, const cv::Mat& current,
                        const Eigen::Vector2d& p_current, const Eigen::Matrix2d& A, int patch_radius, int search_radius,
                        double min_contrast, double accept_below) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const double det = A.determinant();
  if (!(std::abs(det) > 0.1 && std::abs(det) < 10)) return kNaN;
  if (patch_radius < 1 || patch_radius > 15 || search_radius < 0 || search_radius > 8)
    throw std::invalid_argument("patch_difference: patch_radius " + std::to_string(patch_radius) +
                                " outside [1, 15] or search_radius " + std::to_string(search_radius) +
                                " outside [0, 8]");
  const int r = patch_radius, s = search_radius, w = r + s;
  if (!window_inside(reference, p, Eigen::Matrix2d::Identity(), r) || !window_inside(current, p_current, A, w))
    return kNaN;
  const int n = 2 * r + 1, m = 2 * w + 1;
  const double count = n * n;
  // Fixed-size buffers: the largest window is (2 (15 + 8) + 1)^2 samples.
  std::array<float, 31 * 31> ref;
  std::array<float, 47 * 47> cur;
  // The keyframe's patch, normalised; one set of bilinear weights serves every pixel.
  {
    const int x0 = static_cast<int>(p.x()), y0 = static_cast<int>(p.y());
    const float fx = static_cast<float>(p.x() - x0), fy = static_cast<float>(p.y() - y0);
    const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
    double sum = 0, sum2 = 0;
    for (int v = -r; v <= r; ++v) {
      const std::uint8_t* r0 = reference.ptr<std::uint8_t>(y0 + v) + x0;
      const std::uint8_t* r1 = r0 + reference.step[0];
      float* out = &ref[static_cast<std::size_t>((v + r) * n + r)];
      for (int u = -r; u <= r; ++u) {
        const float x = w00 * r0[u] + w01 * r0[u + 1] + w10 * r1[u] + w11 * r1[u + 1];
        out[u] = x;
        sum += x;
        sum2 += static_cast<double>(x) * x;
      }
    }
    const double mean = sum / count;
    const double sd = std::max(std::sqrt(std::max(0.0, sum2 / count - mean * mean)), min_contrast);
    const float fm = static_cast<float>(mean), fs = static_cast<float>(1.0 / sd);
    for (int i = 0; i < n * n; ++i) ref[static_cast<std::size_t>(i)] = (ref[static_cast<std::size_t>(i)] - fm) * fs;
  }
  // D at one shift of the window, given the shifted patch's sum and sum of
  // squares; rows stop once the sum exceeds `limit`.
  auto difference_at = [&](int du, int dv, double csum, double csum2, double limit) {
    const double cmean = csum / count;
    const double csd = std::max(std::sqrt(std::max(0.0, csum2 / count - cmean * cmean)), min_contrast);
    const float fm = static_cast<float>(cmean), fs = static_cast<float>(1.0 / csd);
    double diff = 0;
    for (int v = 0; v < n && diff <= limit; ++v) {
      const float* row = &cur[static_cast<std::size_t>((v + s + dv) * m + s + du)];
      const float* rrow = &ref[static_cast<std::size_t>(v * n)];
      float rsum = 0;
      for (int u = 0; u < n; ++u) rsum += std::abs(rrow[u] - (row[u] - fm) * fs);
      diff += rsum;
    }
    return diff / count;
  };
  // Shift 0 first, from the window's centre alone: a static point usually
  // stops here, and the rest of the window is never sampled.
  sample_warped(current, p_current, A, w, -r, r, cur.data());
  double csum = 0, csum2 = 0;
  for (int v = -r; v <= r; ++v)
    for (int u = -r; u <= r; ++u) {
      const double x = cur[static_cast<std::size_t>((v + w) * m + u + w)];
      csum += x;
      csum2 += x * x;
    }
  double best = difference_at(0, 0, csum, csum2, std::numeric_limits<double>::infinity());
  if (best < accept_below || s == 0) return best;
  // The other shifts, nearest first: the whole window, with its integral
  // images giving every shifted patch's mean and deviation at once.
  sample_warped(current, p_current, A, w, -w, w, cur.data());
  std::array<double, 48 * 48> integral{}, integral2{};
  const int m1 = m + 1;
  for (int v = 0; v < m; ++v) {
    double row = 0, row2 = 0;
    for (int u = 0; u < m; ++u) {
      const double x = cur[static_cast<std::size_t>(v * m + u)];
      row += x;
      row2 += x * x;
      integral[static_cast<std::size_t>((v + 1) * m1 + u + 1)] =
          integral[static_cast<std::size_t>(v * m1 + u + 1)] + row;
      integral2[static_cast<std::size_t>((v + 1) * m1 + u + 1)] =
          integral2[static_cast<std::size_t>(v * m1 + u + 1)] + row2;
    }
  }
  auto box = [&](const std::array<double, 48 * 48>& I, int du, int dv) {
    const int x0 = s + du, y0 = s + dv, x1 = x0 + n, y1 = y0 + n;
    return I[static_cast<std::size_t>(y1 * m1 + x1)] - I[static_cast<std::size_t>(y0 * m1 + x1)] -
           I[static_cast<std::size_t>(y1 * m1 + x0)] + I[static_cast<std::size_t>(y0 * m1 + x0)];
  };
  for (const auto& [du, dv] : shifts_nearest_first(s)) {
    if (du == 0 && dv == 0) continue;
    best = std::min(best, difference_at(du, dv, box(integral, du, dv), box(integral2, du, dv), best * count));
    if (best < accept_below) break;
  }
  return best;
}

AppearanceResult appearance_differences(const FeatureFilterInput& input, const AppearanceOptions& options) {
  if (input.grey.type() != CV_8UC1 || input.grey.empty())
    throw std::invalid_argument("appearance filter: the input's grey image must be non-empty CV_8UC1");
  AppearanceResult result;
  const std::size_t n = input.keypoints.size();
  result.difference.assign(n, std::numeric_limits<double>::quiet_NaN());
  result.reference.assign(n, -1);
  std::vector<std::size_t> refs;
  for (std::size_t r = 0; r < input.references.size() && static_cast<int>(refs.size()) < options.max_references; ++r) {
    const cv::Mat& img = input.references[r].image;
    if (img.empty()) continue;
    if (img.type() != CV_8UC1)
      throw std::invalid_argument("appearance filter: reference keyframe " + std::to_string(r) +
                                  " is not a CV_8UC1 grey image");
    refs.push_back(r);
  }
  if (refs.empty()) return result;
  // K >= 1 checks every frame (no correlation exceeds 1): the histograms would decide nothing.
  if (options.correlation_threshold >= 1.0) {
    result.scene_changed = true;
  } else {
    const cv::Mat current = grey_histogram(input.grey, options.histogram_bins);
    for (std::size_t r : refs) {
      const cv::Mat h = grey_histogram(input.references[r].image, options.histogram_bins);
      result.correlation.push_back(cv::compareHist(current, h, cv::HISTCMP_CORREL));
      if (result.correlation.back() < options.correlation_threshold) result.scene_changed = true;
    }
  }
  if (!result.scene_changed) return result;
  result.pose = robust_pose(input, options.pose);
  if (!result.pose.valid) return result;
  const CameraModel& cam = input.camera;
  const double h = options.patch_radius;
  std::vector<Eigen::Isometry3d> T_cur_ref;
  for (std::size_t r : refs)
    T_cur_ref.push_back(result.pose.T_camera_world * input.references[r].T_camera_world.inverse());
  for (std::size_t i = 0; i < n; ++i) {
    if (!input.has_map_point[i]) continue;
    const Eigen::Vector3d& P = input.map_point_world[i];
    const Eigen::Vector3d pc = result.pose.T_camera_world * P;
    if (pc.z() <= 0) continue;
    const Eigen::Vector2d p_cur = cam.project(pc);
    for (std::size_t k = 0; k < refs.size(); ++k) {
      const FeatureFilterReference& ref = input.references[refs[k]];
      const Eigen::Vector3d pr = ref.T_camera_world * P;
      if (pr.z() <= 0) continue;
      const Eigen::Vector2d p = cam.project(pr);
      // The warp of a fronto-parallel patch at the point's depth in the
      // keyframe, from keyframe pixel offsets to current pixel offsets.
      Eigen::Matrix2d A;
      bool ok = true;
      for (int axis = 0; axis < 2 && ok; ++axis) {
        const Eigen::Vector2d q = p + (axis == 0 ? Eigen::Vector2d(h, 0) : Eigen::Vector2d(0, h));
        const Eigen::Vector3d x = T_cur_ref[k] * cam.unproject(q.x(), q.y(), pr.z());
        if (x.z() <= 0) ok = false;
        if (ok) A.col(axis) = (cam.project(x) - p_cur) / h;
      }
      if (!ok) continue;
      // Only the verdict matters here: stop at the first shift below the threshold.
      const double d = patch_difference(ref.image, p, input.grey, p_cur, A, options.patch_radius, options.search_radius,
                                        options.min_contrast, options.max_difference);
      if (std::isnan(d)) continue;
      result.difference[i] = d;
      result.reference[i] = static_cast<int>(refs[k]);
      break;
    }
  }
  return result;
}

AppearanceFilter::AppearanceFilter(const AppearanceOptions& options) : options_(options) {
  if (std::string e = options_.validate(); !e.empty()) throw std::invalid_argument("appearance filter: " + e);
}

namespace {
AppearanceOptions options_from(const Params& p) {
  AppearanceOptions o;
  o.correlation_threshold = p.real("correlation_threshold");
  o.histogram_bins = static_cast<int>(p.integer("histogram_bins"));
  o.max_references = static_cast<int>(p.integer("max_references"));
  o.patch_radius = static_cast<int>(p.integer("patch_radius"));
  o.search_radius = static_cast<int>(p.integer("search_radius"));
  o.max_difference = p.real("max_difference");
  o.min_contrast = p.real("min_contrast");
  o.pose.source = parse_pose_source(p.text("pose"));
  return o;
}
}  // namespace

AppearanceFilter::AppearanceFilter(const Params& params) : AppearanceFilter(options_from(params)) {}

FeatureFilterInfo AppearanceFilter::info() {
  const AppearanceOptions d;
  FeatureFilterInfo info;
  info.name = "appearance";
  info.summary =
      "scene-change test by histogram correlation, then map points whose warped patch differs from the keyframe's "
      "(thesis 7.2, eq. 7.2)";
  info.params = {
      ParamSpec::real("correlation_threshold", d.correlation_threshold)
          .range(-1, 1)
          .help("K: histogram correlation with a keyframe below which the points are checked (1: every frame)"),
      ParamSpec::integer("histogram_bins", d.histogram_bins).range(2, 256).help("grey-level histogram bins"),
      ParamSpec::integer("max_references", d.max_references).min(1).help("covisible keyframes compared"),
      ParamSpec::integer("patch_radius", d.patch_radius).range(1, 15).unit("px").help("B(p) is (2r+1)^2 pixels"),
      ParamSpec::integer("search_radius", d.search_radius).range(0, 8).unit("px").help("shift d searched in [-s, s]^2"),
      ParamSpec::real("max_difference", d.max_difference)
          .greater_than(0)
          .help("D(p) above which a point has moved or is occluded (zero-mean unit-variance patches: ~0 same, "
                "~1.1 unrelated)"),
      ParamSpec::real("min_contrast", d.min_contrast)
          .greater_than(0)
          .help("grey-level std floor of a patch when normalising"),
      ParamSpec::text("pose", "auto")
          .one_of({"auto", "pnp", "predicted"})
          .help("current pose the map points are projected with"),
  };
  info.make = [](const Params& p) -> std::unique_ptr<FeatureFilter> { return std::make_unique<AppearanceFilter>(p); };
  info.evidence = FeatureEvidence::kGeometric;
  info.reads_previous = false;
  return info;
}

void AppearanceFilter::evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) {
  require_consistent(input, "appearance");
  verdict.reset(input.keypoints.size());
  last_ = appearance_differences(input, options_);
  for (std::size_t i = 0; i < input.keypoints.size(); ++i) {
    if (std::isnan(last_.difference[i])) continue;
    verdict.tested[i] = 1;
    if (last_.difference[i] > options_.max_difference) verdict.dynamic[i] = 1;
  }
}

}  // namespace mspipe::slam
