#include "dynamic/epipolar_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/calib3d.hpp>

namespace mspipe::slam {

std::string EpipolarOptions::validate() const {
  if (!(threshold_px > 0)) return "threshold_px = " + format_option(threshold_px) + " must be > 0";
  if (!(scale_factor >= 1)) return "scale_factor = " + format_option(scale_factor) + " is below the minimum 1";
  if (!(ransac_threshold_px > 0)) return "ransac_threshold_px = " + format_option(ransac_threshold_px) + " must be > 0";
  if (!(confidence > 0 && confidence < 1)) return "confidence = " + format_option(confidence) + " must be in (0, 1)";
  if (max_iterations < 1) return "max_iterations = " + std::to_string(max_iterations) + " is below the minimum 1";
  if (min_matches < 8) return "min_matches = " + std::to_string(min_matches) + " is below the minimum 8";
  if (!(homography_threshold_px > 0))
    return "homography_threshold_px = " + format_option(homography_threshold_px) + " must be > 0";
  if (!(reuse_sigmas >= 0)) return "reuse_sigmas = " + format_option(reuse_sigmas) + " is below the minimum 0";
  if (full_search_every < 1)
    return "full_search_every = " + std::to_string(full_search_every) + " is below the minimum 1";
  return {};
}

namespace {

Eigen::Matrix3d to_eigen(const cv::Mat& F) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = F.at<double>(r, c);
  return out;
}

double line_distance(const Eigen::Matrix3d& F, const Eigen::Vector2d& previous, const Eigen::Vector2d& current) {
  const Eigen::Vector3d l = F * previous.homogeneous();
  const double norm = std::hypot(l.x(), l.y());
  if (norm <= 0) return std::numeric_limits<double>::infinity();
  return std::abs(current.homogeneous().dot(l)) / norm;
}

// F, H and the model choice from these matches, and their distances.
EpipolarResult estimate_from(const std::vector<Eigen::Vector2d>& previous, const std::vector<Eigen::Vector2d>& current,
                             const EpipolarOptions& options, const EpipolarPrior& prior) {
  EpipolarResult result;
  result.estimation_matches = static_cast<int>(previous.size());
  const std::size_t n = previous.size();
  if (static_cast<int>(n) < options.min_matches || n < 8) return result;
  std::vector<cv::Point2d> p0(n), p1(n);
  for (std::size_t i = 0; i < n; ++i) {
    p0[i] = {previous[i].x(), previous[i].y()};
    p1[i] = {current[i].x(), current[i].y()};
  }
  Eigen::Matrix3d Fe = Eigen::Matrix3d::Zero();
  if (prior.may_reuse_f && prior.F.norm() > 0 && prior.inlier_ratio > 0) {
    int inliers = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (line_distance(prior.F, previous[i], current[i]) <= options.ransac_threshold_px) ++inliers;
    const double expected = prior.inlier_ratio * static_cast<double>(n);
    const double sigma = std::sqrt(expected * (1 - prior.inlier_ratio));
    if (static_cast<double>(inliers) >= expected - options.reuse_sigmas * sigma) {
      Fe = prior.F;
      result.reused_f = true;
    }
  }
  if (!result.reused_f) {
    std::vector<std::uint8_t> mask;
    cv::Mat F = cv::findFundamentalMat(p0, p1, cv::FM_RANSAC, options.ransac_threshold_px, options.confidence,
                                       options.max_iterations, mask);
    if (F.rows != 3 || F.cols != 3) return result;
    Fe = to_eigen(F);
  }
  // The 7-point model RANSAC keeps fits its sample exactly and the rest only
  // roughly: refit on all inliers (normalised 8-point), twice, re-selecting them.
  for (int round = 0; round < 2; ++round) {
    std::vector<cv::Point2d> q0, q1;
    for (std::size_t i = 0; i < n; ++i)
      if (line_distance(Fe, previous[i], current[i]) <= options.ransac_threshold_px) {
        q0.push_back(p0[i]);
        q1.push_back(p1[i]);
      }
    if (q0.size() < 8 || static_cast<int>(q0.size()) < options.min_matches) break;
    cv::Mat refit = cv::findFundamentalMat(q0, q1, cv::FM_8POINT);
    if (refit.rows != 3 || refit.cols != 3) break;
    Fe = to_eigen(refit);
  }
  result.F = Fe;
  result.distance_px.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    result.distance_px[i] = line_distance(Fe, previous[i], current[i]);
    if (result.distance_px[i] <= options.ransac_threshold_px) ++result.inliers;
  }
  result.estimated = result.inliers >= 8;
  if (!result.estimated || options.model == EpipolarOptions::Model::kFundamental) return result;
  // A 2-D error has a 1.25 times larger chi-square bound than a 1-D one at the
  // same confidence (sqrt(5.99 / 3.84)).
  const double h_threshold = 1.25 * options.ransac_threshold_px;
  // H matters only when it explains about as many matches as F (GRIC then
  // weighs their errors): the iterations that find, at the confidence, an H
  // with 0.8 times F's inlier ratio. Without this cap a non-planar scene runs
  // RANSAC to max_iterations for an H that cannot win.
  const double w = 0.8 * static_cast<double>(result.inliers) / static_cast<double>(n);
  const double h_iterations = std::ceil(std::log(1 - options.confidence) / std::log(1 - std::pow(w, 4)));
  const int max_h_iterations = std::isfinite(h_iterations)
                                   ? std::clamp(static_cast<int>(h_iterations), 1, options.max_iterations)
                                   : options.max_iterations;
  HomographyRansacOptions ho;
  ho.threshold_px = h_threshold;
  ho.confidence = options.confidence;
  ho.max_iterations = max_h_iterations;
  std::vector<Eigen::Matrix3d> homography_hypotheses;
  if (prior.H.norm() > 0) homography_hypotheses.push_back(prior.H);
  const HomographyRansacResult h = homography_ransac(previous, current, ho, homography_hypotheses);
  if (!h.found) return result;
  result.H = h.H;
  std::vector<double> transfer(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d q = result.H * previous[i].homogeneous();
    transfer[i] =
        std::abs(q.z()) > 1e-12 ? (q.hnormalized() - current[i]).norm() : std::numeric_limits<double>::infinity();
    if (transfer[i] <= h_threshold) ++result.homography_inliers;
  }
  bool use_h = options.model == EpipolarOptions::Model::kHomography;
  if (options.model == EpipolarOptions::Model::kAuto) {
    // GRIC = sum min(e^2 / sigma^2, lambda3 (r - d)) + lambda1 d n + lambda2 k,
    // lambda1 = log r, lambda2 = log(r n), r = 4 (two image points).
    std::vector<double> sorted = result.distance_px;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2), sorted.end());
    result.sigma_px = std::max(1.4826 * sorted[n / 2], 0.05);
    const double s2 = result.sigma_px * result.sigma_px, dn = static_cast<double>(n);
    double gf = 0, gh = 0;
    for (std::size_t i = 0; i < n; ++i) {
      gf += std::min(result.distance_px[i] * result.distance_px[i] / s2, 2.0);
      gh += std::min(transfer[i] * transfer[i] / s2, 4.0);
    }
    result.gric_f = gf + 3 * dn * std::log(4.0) + 7 * std::log(4 * dn);
    result.gric_h = gh + 2 * dn * std::log(4.0) + 8 * std::log(4 * dn);
    use_h = result.gric_h < result.gric_f;
  }
  if (use_h) {
    result.homography = true;
    result.distance_px = std::move(transfer);
  }
  return result;
}

}  // namespace

EpipolarResult epipolar_distances(const std::vector<Eigen::Vector2d>& previous,
                                  const std::vector<Eigen::Vector2d>& current, const EpipolarOptions& options,
                                  const EpipolarPrior& prior, const std::vector<std::uint8_t>& suspected) {
  if (previous.size() != current.size())
    throw std::invalid_argument("epipolar_distances: " + std::to_string(previous.size()) + " previous and " +
                                std::to_string(current.size()) + " current pixels");
  if (!suspected.empty() && suspected.size() != previous.size())
    throw std::invalid_argument("epipolar_distances: " + std::to_string(suspected.size()) + " suspected flags for " +
                                std::to_string(previous.size()) + " matches");
  const std::size_t n = previous.size();
  std::vector<Eigen::Vector2d> p0, p1;
  for (std::size_t i = 0; i < suspected.size(); ++i)
    if (!suspected[i]) {
      p0.push_back(previous[i]);
      p1.push_back(current[i]);
    }
  // Nothing suspected, or too little left to estimate from: every match.
  if (p0.size() == n || static_cast<int>(p0.size()) < std::max(options.min_matches, 8))
    return estimate_from(previous, current, options, prior);
  EpipolarResult result = estimate_from(p0, p1, options, prior);
  if (result.distance_px.empty()) return result;  // no F at all
  // Every match's distance under the chosen model.
  result.distance_px.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (result.homography) {
      const Eigen::Vector3d q = result.H * previous[i].homogeneous();
      result.distance_px[i] =
          std::abs(q.z()) > 1e-12 ? (q.hnormalized() - current[i]).norm() : std::numeric_limits<double>::infinity();
    } else {
      result.distance_px[i] = line_distance(result.F, previous[i], current[i]);
    }
  }
  return result;
}

EpipolarFilter::EpipolarFilter(const EpipolarOptions& options) : options_(options) {
  if (std::string e = options_.validate(); !e.empty()) throw std::invalid_argument("epipolar filter: " + e);
}

namespace {
EpipolarOptions options_from(const Params& p) {
  EpipolarOptions o;
  o.threshold_px = p.real("threshold_px");
  o.scale_factor = p.real("scale_factor");
  o.ransac_threshold_px = p.real("ransac_threshold_px");
  o.confidence = p.real("confidence");
  o.max_iterations = static_cast<int>(p.integer("max_iterations"));
  o.min_matches = static_cast<int>(p.integer("min_matches"));
  const std::string& model = p.text("model");
  o.model = model == "fundamental"  ? EpipolarOptions::Model::kFundamental
            : model == "homography" ? EpipolarOptions::Model::kHomography
                                    : EpipolarOptions::Model::kAuto;
  o.homography_threshold_px = p.real("homography_threshold_px");
  o.reuse_sigmas = p.real("reuse_sigmas");
  o.full_search_every = static_cast<int>(p.integer("full_search_every"));
  return o;
}
}  // namespace

EpipolarFilter::EpipolarFilter(const Params& params) : EpipolarFilter(options_from(params)) {}

FeatureFilterInfo EpipolarFilter::info() {
  const EpipolarOptions d;
  FeatureFilterInfo info;
  info.name = "epipolar";
  info.summary = "features farther than threshold_px from their epipolar line under F by RANSAC (DS-SLAM)";
  info.params = {
      ParamSpec::real("threshold_px", d.threshold_px)
          .greater_than(0)
          .unit("px")
          .help("distance to the epipolar line above which a feature is dynamic, at octave 0"),
      ParamSpec::real("scale_factor", d.scale_factor)
          .range(1, 4)
          .help("the threshold grows by this factor per pyramid octave of the keypoint"),
      ParamSpec::real("ransac_threshold_px", d.ransac_threshold_px)
          .greater_than(0)
          .unit("px")
          .help("inlier distance when estimating the fundamental matrix"),
      ParamSpec::real("confidence", d.confidence).range(0.5, 0.999999).help("RANSAC confidence"),
      ParamSpec::integer("max_iterations", d.max_iterations).min(1).help("RANSAC iterations"),
      ParamSpec::integer("min_matches", d.min_matches)
          .min(8)
          .help("fewer matches with the previous frame: no verdict for this frame"),
      ParamSpec::text("model", "auto")
          .one_of({"auto", "fundamental", "homography"})
          .help("the static-scene model: F, H, or chosen per frame by GRIC (H when the camera barely translates, as "
                "about a trocar, where F is degenerate)"),
      ParamSpec::real("homography_threshold_px", d.homography_threshold_px)
          .greater_than(0)
          .unit("px")
          .help("transfer distance above which a feature is dynamic under the homography, at octave 0"),
      ParamSpec::real("reuse_sigmas", d.reuse_sigmas)
          .min(0)
          .help("the last frame pair's F is reused (refined) when its inliers fall short of its own inlier ratio by "
                "at most this many binomial standard deviations"),
      ParamSpec::integer("full_search_every", d.full_search_every)
          .min(1)
          .help("RANSAC for F at least every this many frames; 1: every frame"),
  };
  info.make = [](const Params& p) -> std::unique_ptr<FeatureFilter> { return std::make_unique<EpipolarFilter>(p); };
  info.evidence = FeatureEvidence::kGeometric;
  return info;
}

void EpipolarFilter::evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) {
  require_consistent(input, "epipolar");
  const std::size_t n = input.keypoints.size();
  verdict.reset(n);
  std::vector<Eigen::Vector2d> previous, current;
  std::vector<std::size_t> index;
  std::vector<std::uint8_t> suspected;  // per match; F and H are estimated without these
  for (std::size_t i = 0; i < n; ++i) {
    if (!input.has_previous[i]) continue;
    previous.push_back(input.previous_pixel[i]);
    current.emplace_back(input.keypoints[i].pt.x, input.keypoints[i].pt.y);
    index.push_back(i);
    suspected.push_back(input.suspected(i) ? 1 : 0);
  }
  // The camera moves smoothly: the last frame pair's F is reused while it
  // explains this pair about as well as its own (a RANSAC for F at least every
  // full_search_every frames), and its H is the homography search's first hypothesis.
  EpipolarPrior prior;
  if (last_.estimated) {
    prior.F = last_.F;
    prior.inlier_ratio = static_cast<double>(last_.inliers) / static_cast<double>(last_.estimation_matches);
    prior.may_reuse_f = frames_since_search_ + 1 < options_.full_search_every;
    prior.H = last_.H;
  }
  last_ = epipolar_distances(previous, current, options_, prior, suspected);
  frames_since_search_ = last_.reused_f ? frames_since_search_ + 1 : 0;
  if (!last_.estimated) return;
  for (std::size_t j = 0; j < index.size(); ++j) {
    const std::size_t i = index[j];
    verdict.tested[i] = 1;
    const double threshold = (last_.homography ? options_.homography_threshold_px : options_.threshold_px) *
                             octave_scale(input.keypoints[i], options_.scale_factor);
    if (last_.distance_px[j] > threshold) verdict.dynamic[i] = 1;
  }
}

}  // namespace mspipe::slam
