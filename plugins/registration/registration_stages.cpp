// Stage adapters over preprocess.hpp, global_registration.hpp, icp.hpp and
// registration_metrics.hpp: registration.preprocess, registration.global,
// registration.icp, eval.registration and eval.label_agreement. Lengths in parameters are in mm and
// converted to the clouds' unit.
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cloud_checks.hpp"
#include "global_registration.hpp"
#include "icp.hpp"
#include "label_agreement.hpp"
#include "model_io.hpp"
#include "mspipe/payloads/mesh.hpp"
#include "mspipe/payloads/point_cloud.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "mspipe/payloads/transform.hpp"
#include "mspipe/plugin.hpp"
#include "preprocess.hpp"
#include "registration_metrics.hpp"
#include "stage_util.hpp"

namespace mspipe::registration {
namespace {

double mm_per_unit(const std::string& unit) {
  const auto m = metres_per_unit(unit);
  if (!m) throw DataError("cloud", "unknown length unit '" + unit + "' (m or mm)");
  return *m * 1000.0;
}

std::string format_mm(double mm) {
  std::ostringstream ss;
  ss << mm << " mm";
  return ss.str();
}

// The source is the model (a file: a latched input) and must be registrable:
// empty (a model its preprocessing emptied) or degenerate, a transform from it
// would be made up, so it is a data error. The target is intra-operative (a
// SLAM map that barely initialised): empty or degenerate, it gives a result
// that is not converged (see empty_cloud_result), for the task layer to refuse.
void require_registrable_source(const PointCloud& cloud) {
  const std::string what = "the source (model) cloud (frame '" + cloud.frame + "')";
  if (!cloud.points || cloud.points->empty())
    throw DataError(what, "no points: nothing to register (a preprocessing that removed every point said why)");
  if (const auto why = registration_degeneracy(cloud)) throw DataError(what, *why + ": nothing to register");
}

std::optional<RegistrationResult> degenerate_target_result(const PointCloud& target, const Eigen::Isometry3d& init) {
  const auto why = registration_degeneracy(target);
  if (!why) return std::nullopt;
  RegistrationResult r;
  r.transform = init;
  r.inlier_rmse = std::numeric_limits<double>::quiet_NaN();
  r.message = "the target cloud has " + *why + ": nothing to register";
  return r;
}

class PreprocessStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("registration.preprocess", "Voxel grid, statistical outlier removal, normals towards a viewpoint")
        .description(
            "Converts the cloud (or a mesh's vertices) to output_unit, keeps one point per voxel (centroid, "
            "majority label), removes statistical outliers, optionally smooths (moving least squares within "
            "smoothing_mm, for noisy intra-operative clouds) and estimates normals within normal_radius_mm "
            "(0: 2 x voxel_mm), flipped to face viewpoint_mm (in the cloud's frame), or keeps the input's normals "
            "(normals: keep; an input without normals gets estimated ones). Reports points_in/points_out.")
        .input<PointCloud>("cloud", "cloud to prepare", kPortOptional)
        .input<TriangleMesh>("mesh", "or a mesh (its vertices)", kPortOptional)
        .output<PointCloud>("cloud", "prepared cloud with normals, in output_unit")
        .param(ParamSpec::real("voxel_mm", 2.0).min(0).unit("mm").help("voxel edge; 0 keeps every point"))
        .param(ParamSpec::integer("outlier_neighbours", 20).min(0).help("k of the outlier removal; 0 disables it"))
        .param(ParamSpec::real("outlier_std_ratio", 2.0).greater_than(0).help("outlier threshold in std deviations"))
        .param(ParamSpec::real("smoothing_mm", 0.0).min(0).unit("mm").help("MLS smoothing radius; 0: none"))
        .param(ParamSpec::real("normal_radius_mm", 0.0).min(0).unit("mm").help("0: 2 x voxel_mm"))
        .param(ParamSpec::reals("viewpoint_mm", {0, 0, 0}).length(3, 3).unit("mm").help("normals face this point"))
        .param(ParamSpec::text("normals", "estimate")
                   .one_of({"estimate", "keep"})
                   .help("keep: the input's own normals (a model's outward normals), averaged per voxel"))
        .param(ParamSpec::text("output_unit", "mm").one_of({"mm", "m"}).help("unit of the emitted cloud"));
  }
  void configure(const Params& p) override {
    voxel_mm_ = p.real("voxel_mm");
    normal_radius_mm_ = p.real("normal_radius_mm");
    smoothing_mm_ = p.real("smoothing_mm");
    options_.outlier_neighbours = static_cast<int>(p.integer("outlier_neighbours"));
    options_.outlier_std_ratio = p.real("outlier_std_ratio");
    const auto& v = p.reals("viewpoint_mm");
    viewpoint_mm_ = Eigen::Vector3d(v[0], v[1], v[2]);
    output_unit_ = p.text("output_unit");
    options_.estimate_normals = p.text("normals") == "estimate";
    if (voxel_mm_ == 0 && normal_radius_mm_ == 0)
      throw ConfigError("set voxel_mm or normal_radius_mm (normals need a radius)");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    PointCloud input;
    double ts = in.timestamp("cloud");
    if (auto c = in.get<PointCloud>("cloud")) {
      input = *c;
    } else if (auto m = in.get<TriangleMesh>("mesh")) {
      input = mesh_to_cloud(*m);
      ts = in.timestamp("mesh");
    } else {
      throw ConfigError("connect 'cloud' or 'mesh'");
    }
    const double k = unit_factor(input.unit, output_unit_);
    if (k != 1.0) {
      auto pts = std::make_shared<PointCloud::Cloud>(*input.points);
      for (auto& q : pts->points) q.getVector3fMap() *= static_cast<float>(k);
      input.points = pts;
    }
    input.unit = output_unit_;
    const double to_unit = 1.0 / mm_per_unit(output_unit_);
    PreprocessOptions o = options_;
    o.voxel_size = voxel_mm_ * to_unit;
    o.normal_radius = normal_radius_mm_ * to_unit;
    o.smoothing_radius = smoothing_mm_ * to_unit;
    o.viewpoint = viewpoint_mm_ * to_unit;
    PreprocessResult r = preprocess(input, o);
    context().metric("points_in", static_cast<double>(r.input_points));
    context().metric("points_after_voxel", static_cast<double>(r.after_voxel));
    context().metric("points_out", static_cast<double>(r.cloud.points->size()));
    if (r.input_points > 0 && r.cloud.points->empty()) {
      // Every point removed (typically normals without neighbours within the radius): nothing left to register.
      const double radius = normal_radius_mm_ > 0 ? normal_radius_mm_ : 2 * voxel_mm_;
      std::string why = "all " + std::to_string(r.input_points) + " points were removed by preprocessing (" +
                        std::to_string(r.after_voxel) + " after the voxel grid, " + std::to_string(r.after_outliers) +
                        " after the outlier removal, " + std::to_string(r.without_normal) +
                        " without a normal: too few neighbours within " + format_mm(radius) + ")";
      const std::string note = implausible_extent_note(finite_extent(input), input.unit);
      why += note.empty() ? ": check voxel_mm and normal_radius_mm against the cloud's spacing" : "; " + note;
      // A warning, not an error: an intra-operative map emptied here is refused downstream (not converged);
      // an emptied model is a data error at registration.global / .icp.
      context().warn("the cloud of frame '" + input.frame + "': " + why + ": nothing left to register");
    }
    if (!r.cloud.points->empty() && r.cloud.points->size() < 10)
      context().warn("fewer than 10 points left after preprocessing");
    out.emit("cloud", std::move(r.cloud), ts);
    return Flow::kContinue;
  }

 private:
  PreprocessOptions options_;
  double voxel_mm_ = 2, normal_radius_mm_ = 0, smoothing_mm_ = 0;
  Eigen::Vector3d viewpoint_mm_ = Eigen::Vector3d::Zero();
  std::string output_unit_ = "mm";
};

class GlobalStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("registration.global", "Feature-based registration without initial guess (ISS, FPFH, RANSAC, SVD)")
        .description(
            "ISS keypoints (radii 6x/4x voxel), FPFH (fpfh_radius_factor x voxel), the `candidates` nearest "
            "neighbours in feature space of each keypoint of the partial cloud (within the same label when both "
            "clouds are labelled and use_labels), RANSAC over 3-point samples pre-rejected by edge length and "
            "normal agreement in each hypothesis's frame, one-to-one inlier counting (ransac_distance_factor x "
            "voxel), SVD on the inliers; the best `hypotheses` are each polished by verify_iterations of "
            "point-to-plane ICP and the one explaining most of the partial cloud wins. The partial cloud is the "
            "one lying inside the other (a view of a model, an object in a scene): by default the one with fewer "
            "points. With init_file set, matching is skipped and that 4x4 T_target_source is passed on. Reports "
            "<node>.fitness (of the partial cloud), .inlier_rmse_mm, .converged, .inliers; fewer than "
            "min_inliers or a fitness below min_fitness warns (and fails the quality gate with "
            "require_convergence). An empty target (a SLAM map that never initialised) gives the same: not "
            "converged, fitness 0, the initial guess (or identity) passed on, and so does a target with fewer than 10 "
            "points, all at one place or on one line. Such a source (the model) is a data error: nothing to "
            "register.")
        .input<PointCloud>("source", "model with normals (registration.preprocess)", kPortLatched)
        .input<PointCloud>("target", "intra-operative cloud with normals, same unit")
        .output<Transform>("transform", "T_target_source")
        .param(ParamSpec::real("voxel_mm", 2.0).greater_than(0).unit("mm").help("the clouds' voxel size"))
        .param(ParamSpec::flag("use_iss", true).help("false: every point is a keypoint"))
        .param(ParamSpec::real("fpfh_radius_factor", 5.0).greater_than(0).help("FPFH radius / voxel"))
        .param(ParamSpec::integer("candidates", 2).range(1, 20).help("feature neighbours per partial-cloud keypoint"))
        .param(ParamSpec::flag("mutual", false).help("keep only matches found from both sides"))
        .param(ParamSpec::text("partial", "auto")
                   .one_of({"auto", "source", "target"})
                   .help("the cloud lying inside the other; auto: the one with fewer points"))
        .param(ParamSpec::real("ransac_distance_factor", 1.5).greater_than(0).help("RANSAC inlier distance / voxel"))
        .param(ParamSpec::integer("ransac_iterations", 200000).min(1).help("at most; fewer once confident"))
        .param(ParamSpec::real("ransac_confidence", 0.9999).greater_than(0).max(0.999999))
        .param(ParamSpec::real("edge_similarity", 0.9).range(0, 1).help("sample pre-rejection; 0 disables"))
        .param(ParamSpec::real("normal_max_angle_deg", 45.0).range(0, 180).unit("deg").help("0 disables"))
        .param(ParamSpec::integer("hypotheses", 8).range(1, 100).help("hypotheses verified on the whole clouds"))
        .param(ParamSpec::integer("verify_iterations", 20).range(0, 1000).help("ICP iterations per hypothesis"))
        .param(ParamSpec::flag("use_labels", true).help("match within labels when both clouds carry them"))
        .param(ParamSpec::integer("min_inliers", 8).min(3))
        .param(ParamSpec::real("min_fitness", 0.3).range(0, 1).help("of the partial cloud; below: not converged"))
        .param(ParamSpec::integer("seed", 1).min(0).help("RANSAC sampling seed"))
        .param(ParamSpec::flag("require_convergence", false).help("fail the quality gate when not converged"))
        .param(ParamSpec::path("init_file", "").help("4x4 initial guess: skips feature matching"));
  }
  void configure(const Params& p) override {
    voxel_mm_ = p.real("voxel_mm");
    o_.use_iss = p.flag("use_iss");
    o_.fpfh_radius_factor = p.real("fpfh_radius_factor");
    o_.candidates = static_cast<int>(p.integer("candidates"));
    o_.mutual = p.flag("mutual");
    o_.partial = *parse_partial_cloud(p.text("partial"));
    o_.ransac_distance_factor = p.real("ransac_distance_factor");
    o_.ransac_iterations = static_cast<int>(p.integer("ransac_iterations"));
    o_.ransac_confidence = p.real("ransac_confidence");
    o_.edge_similarity = p.real("edge_similarity");
    o_.normal_max_angle_deg = p.real("normal_max_angle_deg");
    o_.hypotheses = static_cast<int>(p.integer("hypotheses"));
    o_.verify_iterations = static_cast<int>(p.integer("verify_iterations"));
    o_.use_labels = p.flag("use_labels");
    o_.min_inliers = static_cast<int>(p.integer("min_inliers"));
    o_.min_fitness = p.real("min_fitness");
    o_.seed = static_cast<std::uint64_t>(p.integer("seed"));
    require_ = p.flag("require_convergence");
    if (!p.path("init_file").empty()) init_ = read_transform_file(p.path("init_file"));
    GlobalOptions check = o_;
    check.voxel_size = voxel_mm_;
    if (const auto problem = check.validate(); !problem.empty()) throw ConfigError(problem);
  }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto source = in.get<PointCloud>("source");
    const auto target = in.get<PointCloud>("target");
    const double mm = mm_per_unit(target->unit);
    require_registrable_source(*source);
    RegistrationResult r;
    if (auto empty = empty_cloud_result(*source, *target, init_.value_or(Eigen::Isometry3d::Identity()))) {
      r = *empty;
    } else if (auto bad = degenerate_target_result(*target, init_.value_or(Eigen::Isometry3d::Identity()))) {
      r = *bad;
    } else if (init_) {
      r.transform = *init_;
      r.converged = true;
      r.message = "initial guess from init_file";
      const AlignmentQuality q =
          evaluate_alignment(*source, *target, r.transform, o_.ransac_distance_factor * voxel_mm_ / mm);
      r.fitness = q.fitness;
      r.inlier_rmse = q.inlier_rmse;
    } else {
      GlobalOptions o = o_;
      o.voxel_size = voxel_mm_ / mm;
      r = global_registration(*source, *target, o);
    }
    report_result(context(), r, mm, require_);
    out.emit("transform", to_transform(r, *source, *target), in.timestamp("target"));
    return Flow::kContinue;
  }

 private:
  GlobalOptions o_;
  double voxel_mm_ = 2;
  bool require_ = false;
  std::optional<Eigen::Isometry3d> init_;
};

class IcpStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("registration.icp", "Point-to-plane (or point-to-point) ICP refinement")
        .description(
            "Refines the initial transform (input 'init', else init_file, else identity) by point-to-plane "
            "(Gauss-Newton on the fixed cloud's tangent planes) or point-to-point (SVD) ICP; correspondences "
            "farther than max_correspondence_mm are ignored. With partial_target the target (a partial view) "
            "moves onto the complete source. Converged when an update moves less than translation_tolerance_mm "
            "and rotates less than rotation_tolerance_deg, when the relative MSE change falls below "
            "relative_mse_tolerance or when the iteration alternates between two states, with fitness >= "
            "min_fitness; the iteration limit is not convergence. Reports <node>.fitness (of the moving cloud "
            "within max_correspondence_mm), .inlier_rmse_mm, .iterations, .converged. An empty target is not "
            "converged (fitness 0) and passes the initial transform on, as does a target with fewer than 10 points, "
            "all at one place or on one line; such a source, or an empty one, is a data error.")
        .input<PointCloud>("source", "model (normals optional)", kPortLatched)
        .input<PointCloud>("target", "intra-operative cloud (normals needed for point-to-plane)")
        .input<Transform>("init", "initial T_target_source, zipped with target", kPortOptional)
        .output<Transform>("transform", "refined T_target_source")
        .param(ParamSpec::text("method", "point_to_plane").one_of({"point_to_plane", "point_to_point"}))
        .param(ParamSpec::real("max_correspondence_mm", 4.0).greater_than(0).unit("mm"))
        .param(ParamSpec::integer("max_iterations", 50).min(1))
        .param(ParamSpec::real("translation_tolerance_mm", 1e-3).min(0).unit("mm"))
        .param(ParamSpec::real("rotation_tolerance_deg", 1e-4).min(0).unit("deg"))
        .param(ParamSpec::real("relative_mse_tolerance", 1e-6).min(0))
        .param(ParamSpec::real("min_fitness", 0.05)
                   .range(0, 1)
                   .help("fraction of source points with a target within max_correspondence_mm"))
        .param(ParamSpec::flag("partial_target", true)
                   .help("align the target onto the source and invert (the target is a partial view of the model)"))
        .param(ParamSpec::flag("require_convergence", false).help("fail the quality gate when not converged"))
        .param(ParamSpec::path("init_file", "").help("4x4 initial guess when 'init' is unconnected"));
  }
  void configure(const Params& p) override {
    o_.method = *parse_icp_method(p.text("method"));
    max_mm_ = p.real("max_correspondence_mm");
    tol_mm_ = p.real("translation_tolerance_mm");
    o_.max_iterations = static_cast<int>(p.integer("max_iterations"));
    o_.rotation_tolerance_deg = p.real("rotation_tolerance_deg");
    o_.relative_mse_tolerance = p.real("relative_mse_tolerance");
    o_.min_fitness = p.real("min_fitness");
    o_.partial_target = p.flag("partial_target");
    require_ = p.flag("require_convergence");
    if (!p.path("init_file").empty()) init_ = read_transform_file(p.path("init_file"));
  }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto source = in.get<PointCloud>("source");
    const auto target = in.get<PointCloud>("target");
    const double mm = mm_per_unit(target->unit);
    require_registrable_source(*source);
    Eigen::Isometry3d init = init_;
    if (auto t = in.get<Transform>("init")) init = t->T_to_from;
    IcpOptions o = o_;
    o.max_correspondence_distance = max_mm_ / mm;
    o.translation_tolerance = tol_mm_ / mm;
    auto unusable = empty_cloud_result(*source, *target, init);
    if (!unusable) unusable = degenerate_target_result(*target, init);
    const RegistrationResult r = unusable ? *unusable : icp(*source, *target, init, o);
    report_result(context(), r, mm, require_);
    out.emit("transform", to_transform(r, *source, *target), in.timestamp("target"));
    return Flow::kContinue;
  }

 private:
  IcpOptions o_;
  double max_mm_ = 4, tol_mm_ = 1e-3;
  bool require_ = false;
  Eigen::Isometry3d init_ = Eigen::Isometry3d::Identity();
};

class EvalRegistrationStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("eval.registration", "Registration accuracy against a ground-truth transform, or its fitness")
        .description(
            "With a ground truth (input or groundtruth_file, 4x4 T_target_model in 'unit'): <node>.rot_err_deg, "
            ".trans_err_mm and .tre_rmse_mm (RMS over the model's vertices, or over the origin when no model is "
            "connected). Always: .fitness and .inlier_rmse_mm carried by the transform. fail_above (mm) gates "
            "the TRE (or the inlier RMSE without ground truth); fitness below min_fitness also fails the gate.")
        .input<Transform>("transform", "estimated T_target_model")
        .input<Transform>("groundtruth", "ground-truth T_target_model, zipped with the estimates", kPortOptional)
        .input<TriangleMesh>("model", "model whose vertices are the TRE targets", kPortLatched | kPortOptional)
        .param(ParamSpec::path("groundtruth_file", "").help("4x4 ground truth when the input is unconnected"))
        .param(ParamSpec::text("unit", "mm").one_of({"mm", "m"}).help("unit of the transforms' translations"))
        .param(ParamSpec::real("fail_above").optional().min(0).unit("mm").help("quality gate on TRE / inlier RMSE"))
        .param(ParamSpec::real("min_fitness", 0.0).range(0, 1).help("quality gate on fitness"));
  }
  void configure(const Params& p) override {
    if (!p.path("groundtruth_file").empty()) groundtruth_ = read_transform_file(p.path("groundtruth_file"));
    mm_ = mm_per_unit(p.text("unit"));
    if (p.has("fail_above")) fail_above_ = p.real("fail_above");
    min_fitness_ = p.real("min_fitness");
  }
  Flow process(const Inputs& in, Outputs&) override {
    const auto T = in.get<Transform>("transform");
    auto& ctx = context();
    std::optional<Eigen::Isometry3d> gt = groundtruth_;
    if (auto g = in.get<Transform>("groundtruth")) gt = g->T_to_from;
    ctx.metric("fitness", T->fitness);
    ctx.metric("inlier_rmse_mm", T->rmse * mm_);
    double gated = T->rmse * mm_;
    std::string gated_name = "inlier RMSE";
    if (gt) {
      std::vector<Eigen::Vector3d> targets;
      if (auto model = in.get<TriangleMesh>("model")) {
        const double k = unit_factor(model->unit, mm_ == 1.0 ? "mm" : "m");
        for (const auto& v : model->vertices) targets.push_back(v.cast<double>() * k);
      }
      if (targets.empty()) targets.emplace_back(0, 0, 0);
      const double tre = tre_rmse(T->T_to_from, *gt, targets) * mm_;
      ctx.metric("rot_err_deg", rotation_error_deg(T->T_to_from, *gt));
      ctx.metric("trans_err_mm", translation_error(T->T_to_from, *gt) * mm_);
      ctx.metric("tre_rmse_mm", tre);
      gated = tre;
      gated_name = "TRE";
    }
    if (fail_above_ && !(gated <= *fail_above_))
      ctx.fail_quality_gate(gated_name + " " + std::to_string(gated) + " mm above " + std::to_string(*fail_above_) +
                            " mm");
    if (min_fitness_ > 0 && !(T->fitness >= min_fitness_))
      ctx.fail_quality_gate("fitness " + std::to_string(T->fitness) + " below " + std::to_string(min_fitness_));
    return Flow::kContinue;
  }

 private:
  std::optional<Eigen::Isometry3d> groundtruth_;
  double mm_ = 1;
  std::optional<double> fail_above_;
  double min_fitness_ = 0;
};

class EvalLabelAgreementStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("eval.label_agreement", "Labels of a cloud against a labelled model at the same place")
        .description(
            "For each point of the labelled cloud (a semantic SLAM map), the nearest vertex of the labelled model "
            "(its ground truth, in the same frame) within max_distance_mm: <node>.agreement (share of the matched "
            "points whose label is the vertex's), .matched, .points, and per label the map claims "
            ".precision.<name> and .matched.<name> (Table 7.1 names). min_agreement gates the run (exit 3).")
        .input<PointCloud>("cloud", "labelled cloud")
        .input<TriangleMesh>("model", "labelled model in the cloud's frame", kPortLatched)
        .param(ParamSpec::real("max_distance_mm", 5.0).greater_than(0).unit("mm").help("match radius"))
        .param(ParamSpec::real("min_agreement").optional().range(0, 1).help("quality gate on agreement"));
  }
  void configure(const Params& p) override {
    max_distance_mm_ = p.real("max_distance_mm");
    if (p.has("min_agreement")) min_agreement_ = p.real("min_agreement");
  }
  Flow process(const Inputs& in, Outputs&) override {
    const auto cloud = in.get<PointCloud>("cloud");
    const auto model = in.get<TriangleMesh>("model");
    auto& ctx = context();
    if (cloud->labels.empty() || cloud->labels.size() != cloud->points->size())
      throw DataError("input 'cloud'", "has no labels (" + std::to_string(cloud->labels.size()) + " for " +
                                           std::to_string(cloud->points->size()) + " points)");
    if (model->labels.empty()) throw DataError("input 'model'", "has no vertex labels");
    const double k = unit_factor(model->unit, cloud->unit);
    std::vector<Eigen::Vector3d> points, vertices;
    points.reserve(cloud->points->size());
    for (const auto& q : *cloud->points) points.emplace_back(q.x, q.y, q.z);
    for (const auto& v : model->vertices) vertices.push_back(v.cast<double>() * k);
    LabelAgreementOptions o;
    o.max_distance = max_distance_mm_ / mm_per_unit(cloud->unit);
    const LabelAgreement a = label_agreement(points, cloud->labels, vertices, model->labels, o);
    ctx.metric("agreement", a.agreement());
    ctx.metric("matched", static_cast<double>(a.matched));
    ctx.metric("points", static_cast<double>(a.points));
    for (const auto& [label, c] : a.per_label) {
      const std::string name = surgical_label_name(label);
      ctx.metric("precision." + name, c.matched ? static_cast<double>(c.agreeing) / static_cast<double>(c.matched) : 0);
      ctx.metric("matched." + name, static_cast<double>(c.matched));
    }
    if (min_agreement_ && !(a.agreement() >= *min_agreement_))
      ctx.fail_quality_gate("label agreement " + std::to_string(a.agreement()) + " below " +
                            std::to_string(*min_agreement_));
    return Flow::kContinue;
  }

 private:
  double max_distance_mm_ = 5;
  std::optional<double> min_agreement_;
};

}  // namespace
}  // namespace mspipe::registration

MSPIPE_STAGE(mspipe::registration::PreprocessStage)
MSPIPE_STAGE(mspipe::registration::GlobalStage)
MSPIPE_STAGE(mspipe::registration::IcpStage)
MSPIPE_STAGE(mspipe::registration::EvalRegistrationStage)
MSPIPE_STAGE(mspipe::registration::EvalLabelAgreementStage)
