#include "dynamic/reprojection_filter.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace mspipe::slam {

std::string ReprojectionOptions::validate() const {
  if (std::string e = pose.validate(); !e.empty()) return e;
  if (!(sigma_px > 0)) return "sigma_px = " + format_option(sigma_px) + " must be > 0";
  if (!(scale_factor >= 1)) return "scale_factor = " + format_option(scale_factor) + " is below the minimum 1";
  if (!(chi2 > 0)) return "chi2 = " + format_option(chi2) + " must be > 0";
  return {};
}

ReprojectionResult reprojection_errors(const FeatureFilterInput& input, const RobustPoseOptions& options) {
  ReprojectionResult result;
  result.error_px.assign(input.keypoints.size(), std::numeric_limits<double>::quiet_NaN());
  result.pose = robust_pose(input, options);
  if (!result.pose.valid) return result;
  for (std::size_t i = 0; i < input.keypoints.size(); ++i) {
    if (!input.has_map_point[i]) continue;
    const Eigen::Vector3d pc = result.pose.T_camera_world * input.map_point_world[i];
    if (pc.z() <= 0) continue;
    const Eigen::Vector2d uv = input.camera.project(pc);
    result.error_px[i] = std::hypot(uv.x() - input.keypoints[i].pt.x, uv.y() - input.keypoints[i].pt.y);
  }
  return result;
}

ReprojectionFilter::ReprojectionFilter(const ReprojectionOptions& options) : options_(options) {
  if (std::string e = options_.validate(); !e.empty()) throw std::invalid_argument("reprojection filter: " + e);
}

namespace {
ReprojectionOptions options_from(const Params& p) {
  ReprojectionOptions o;
  o.pose.source = parse_pose_source(p.text("pose"));
  o.pose.min_matches = static_cast<int>(p.integer("min_matches"));
  o.pose.iterations = static_cast<int>(p.integer("ransac_iterations"));
  o.pose.ransac_threshold_px = p.real("ransac_threshold_px");
  o.pose.refine_threshold_px = p.real("refine_threshold_px");
  o.pose.prediction_inlier_ratio = p.real("prediction_inlier_ratio");
  o.sigma_px = p.real("sigma_px");
  o.scale_factor = p.real("scale_factor");
  o.pose.scale_factor = o.scale_factor;
  o.chi2 = p.real("chi2");
  return o;
}
}  // namespace

ReprojectionFilter::ReprojectionFilter(const Params& params) : ReprojectionFilter(options_from(params)) {}

FeatureFilterInfo ReprojectionFilter::info() {
  const ReprojectionOptions d;
  FeatureFilterInfo info;
  info.name = "reprojection";
  info.summary = "map points whose reprojection error under a robust pose exceeds a chi-square bound (Zou and Tan)";
  info.params = {
      ParamSpec::text("pose", "auto")
          .one_of({"auto", "pnp", "predicted"})
          .help("pose the errors are measured under: PnP RANSAC on the map-point matches, the predicted pose, or "
                "PnP falling back to the prediction"),
      ParamSpec::real("sigma_px", d.sigma_px)
          .greater_than(0)
          .unit("px")
          .help("std of a static feature's position at octave 0"),
      ParamSpec::real("scale_factor", d.scale_factor).range(1, 4).help("sigma grows by this factor per octave"),
      ParamSpec::real("chi2", d.chi2)
          .greater_than(0)
          .help("bound on error^2/sigma^2 of a static point (chi-square, 2 dof: 5.991 is 95 %)"),
      ParamSpec::integer("min_matches", d.pose.min_matches).min(6).help("map-point matches needed for PnP"),
      ParamSpec::integer("ransac_iterations", d.pose.iterations).min(1).help("PnP RANSAC iterations"),
      ParamSpec::real("ransac_threshold_px", d.pose.ransac_threshold_px)
          .greater_than(0)
          .unit("px")
          .help("PnP RANSAC inlier distance"),
      ParamSpec::real("refine_threshold_px", d.pose.refine_threshold_px)
          .greater_than(0)
          .unit("px")
          .help("final inlier distance of the PnP refinement (at octave 0), at most ransac_threshold_px"),
      ParamSpec::real("prediction_inlier_ratio", d.pose.prediction_inlier_ratio)
          .greater_than(0.5)
          .max(1)
          .help("share of the matches within ransac_threshold_px of the predicted pose above which PnP refines "
                "from the prediction instead of running RANSAC (1: always RANSAC unless every match agrees)"),
  };
  info.make = [](const Params& p) -> std::unique_ptr<FeatureFilter> { return std::make_unique<ReprojectionFilter>(p); };
  info.evidence = FeatureEvidence::kGeometric;
  info.reads_previous = false;
  return info;
}

void ReprojectionFilter::evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) {
  require_consistent(input, "reprojection");
  verdict.reset(input.keypoints.size());
  last_ = reprojection_errors(input, options_.pose);
  for (std::size_t i = 0; i < input.keypoints.size(); ++i) {
    const double e = last_.error_px[i];
    if (std::isnan(e)) continue;
    verdict.tested[i] = 1;
    const double sigma = options_.sigma_px * octave_scale(input.keypoints[i], options_.scale_factor);
    if (e * e > options_.chi2 * sigma * sigma) verdict.dynamic[i] = 1;
  }
}

}  // namespace mspipe::slam
