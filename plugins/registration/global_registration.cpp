// Global registration (see global_registration.hpp): features.hpp gives the
// descriptors, correspondence_ransac.hpp the robust estimate, icp.hpp the
// verification.
#include "global_registration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "correspondence_ransac.hpp"
#include "features.hpp"
#include "icp.hpp"
#include "registration_metrics.hpp"

namespace mspipe::registration {
namespace {

// Keypoints of one cloud with their descriptors.
struct Described {
  std::vector<Eigen::Vector3f> xyz, normals;
  std::vector<Fpfh> features;
  std::vector<std::uint16_t> labels;  // per keypoint (empty: unlabelled)
};

Described describe(const PointCloud& cloud, const GlobalOptions& o) {
  std::vector<int> candidates;
  if (o.use_iss)
    candidates = iss_keypoints(cloud, o.iss_salient_factor * o.voxel_size, o.iss_non_max_factor * o.voxel_size);
  if (static_cast<int>(candidates.size()) < o.min_keypoints) {
    candidates.resize(cloud.points->size());
    for (std::size_t i = 0; i < candidates.size(); ++i) candidates[i] = static_cast<int>(i);
  }
  std::vector<bool> valid;
  const std::vector<Fpfh> features = fpfh_features(cloud, candidates, o.fpfh_radius_factor * o.voxel_size, valid);
  Described d;
  const bool labelled = cloud.labels.size() == cloud.points->size();
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    if (!valid[k]) continue;
    const auto& p = (*cloud.points)[candidates[k]];
    d.xyz.emplace_back(p.x, p.y, p.z);
    d.normals.emplace_back(p.normal_x, p.normal_y, p.normal_z);
    d.features.push_back(features[k]);
    if (labelled) d.labels.push_back(cloud.labels[candidates[k]]);
  }
  return d;
}

// The `k` nearest keypoints in feature space of each keypoint of `part` among
// those of `whole` (per label group when `by_label`); `mutual` keeps a pair
// only when the part's keypoint is also among the k nearest of the whole's.
// Matches are (part index, whole index, feature distance).
std::vector<PointMatch> match(const Described& part, const Described& whole, bool by_label, int k, bool mutual) {
  std::map<int, std::vector<int>> part_groups, whole_groups;  // label (or -1) -> keypoint indices
  for (std::size_t i = 0; i < part.features.size(); ++i)
    part_groups[by_label ? part.labels[i] : -1].push_back(static_cast<int>(i));
  for (std::size_t i = 0; i < whole.features.size(); ++i)
    whole_groups[by_label ? whole.labels[i] : -1].push_back(static_cast<int>(i));
  std::vector<PointMatch> out;
  std::vector<int> idx;
  std::vector<float> d2;
  for (const auto& [label, part_members] : part_groups) {
    const auto w = whole_groups.find(label);
    if (w == whole_groups.end()) continue;
    const std::vector<int>& whole_members = w->second;
    std::vector<Fpfh> whole_f, part_f;
    for (int i : whole_members) whole_f.push_back(whole.features[i]);
    for (int i : part_members) part_f.push_back(part.features[i]);
    const FeatureIndex whole_index(whole_f);
    std::vector<std::vector<int>> back;  // whole member -> its k nearest part members
    if (mutual) {
      const FeatureIndex part_index(part_f);
      back.resize(whole_members.size());
      for (std::size_t j = 0; j < whole_members.size(); ++j) {
        part_index.nearest(whole_f[j], k, idx, d2);
        back[j] = idx;
      }
    }
    for (std::size_t i = 0; i < part_members.size(); ++i) {
      const int found = whole_index.nearest(part_f[i], k, idx, d2);
      for (int c = 0; c < found; ++c) {
        if (mutual && std::find(back[idx[c]].begin(), back[idx[c]].end(), static_cast<int>(i)) == back[idx[c]].end())
          continue;
        out.push_back({part_members[i], whole_members[idx[c]], std::sqrt(d2[c])});
      }
    }
  }
  return out;
}

}  // namespace

std::optional<PartialCloud> parse_partial_cloud(const std::string& name) {
  if (name == "auto") return PartialCloud::kAuto;
  if (name == "source") return PartialCloud::kSource;
  if (name == "target") return PartialCloud::kTarget;
  return std::nullopt;
}

std::string GlobalOptions::validate() const {
  auto bad = [](const std::string& field, double value, const std::string& bound) {
    return field + " = " + std::to_string(value) + " must be " + bound;
  };
  if (!(voxel_size > 0) || !std::isfinite(voxel_size)) return bad("voxel_size", voxel_size, "> 0");
  if (!(iss_salient_factor > 0)) return bad("iss_salient_factor", iss_salient_factor, "> 0");
  if (!(iss_non_max_factor > 0)) return bad("iss_non_max_factor", iss_non_max_factor, "> 0");
  if (min_keypoints < 0) return bad("min_keypoints", min_keypoints, ">= 0");
  if (!(fpfh_radius_factor > 0)) return bad("fpfh_radius_factor", fpfh_radius_factor, "> 0");
  if (candidates < 1 || candidates > 20) return bad("candidates", candidates, "in [1, 20]");
  if (!(ransac_distance_factor > 0)) return bad("ransac_distance_factor", ransac_distance_factor, "> 0");
  if (ransac_iterations < 1) return bad("ransac_iterations", ransac_iterations, ">= 1");
  if (!(ransac_confidence > 0 && ransac_confidence < 1))
    return bad("ransac_confidence", ransac_confidence, "in (0, 1)");
  if (!(edge_similarity >= 0 && edge_similarity <= 1)) return bad("edge_similarity", edge_similarity, "in [0, 1]");
  if (!(normal_max_angle_deg >= 0 && normal_max_angle_deg <= 180))
    return bad("normal_max_angle_deg", normal_max_angle_deg, "in [0, 180]");
  if (hypotheses < 1) return bad("hypotheses", hypotheses, ">= 1");
  if (verify_iterations < 0) return bad("verify_iterations", verify_iterations, ">= 0");
  if (min_inliers < 3) return bad("min_inliers", min_inliers, ">= 3");
  if (!(min_fitness >= 0 && min_fitness <= 1)) return bad("min_fitness", min_fitness, "in [0, 1]");
  return {};
}

RegistrationResult global_registration(const PointCloud& source, const PointCloud& target,
                                       const GlobalOptions& options) {
  if (const auto problem = options.validate(); !problem.empty())
    throw std::invalid_argument("global registration: " + problem);
  if (!source.has_normals || !target.has_normals)
    throw std::invalid_argument("global registration needs normals on both clouds (preprocess them)");
  if (source.unit != target.unit)
    throw std::invalid_argument("source unit '" + source.unit + "' differs from target unit '" + target.unit + "'");
  if (source.points->empty() || target.points->empty())
    throw std::invalid_argument("global registration needs non-empty clouds");
  const auto start = std::chrono::steady_clock::now();
  const bool target_is_part = options.partial == PartialCloud::kTarget ||
                              (options.partial == PartialCloud::kAuto && target.points->size() < source.points->size());
  const PointCloud& part_cloud = target_is_part ? target : source;
  const PointCloud& whole_cloud = target_is_part ? source : target;

  const Described part = describe(part_cloud, options);
  const Described whole = describe(whole_cloud, options);
  const bool by_label = options.use_labels && !part.labels.empty() && !whole.labels.empty();
  const std::vector<PointMatch> matches = match(part, whole, by_label, options.candidates, options.mutual);

  // RANSAC estimates T_whole_part.
  const double tau = options.ransac_distance_factor * options.voxel_size;
  RansacOptions ro;
  ro.inlier_distance = tau;
  ro.max_iterations = options.ransac_iterations;
  ro.min_iterations = std::min(1000, options.ransac_iterations);
  ro.confidence = options.ransac_confidence;
  ro.edge_similarity = options.edge_similarity;
  ro.min_edge = 2.0 * tau;
  ro.normal_max_angle_deg = options.normal_max_angle_deg;
  ro.hypotheses = options.hypotheses;
  ro.seed = options.seed;
  const RansacResult ransac = ransac_rigid(part.xyz, part.normals, whole.xyz, whole.normals, matches, ro);

  // Verification on the whole clouds: the part moves, the whole is fixed.
  IcpOptions verify;
  verify.method = IcpMethod::kPointToPlane;
  verify.max_correspondence_distance = 2.0 * tau;
  verify.max_iterations = std::max(1, options.verify_iterations);
  verify.inlier_distance = tau;
  verify.min_fitness = 0;
  verify.partial_target = target_is_part;
  std::optional<Eigen::Isometry3d> G_whole_part;
  if (options.diagnostic_groundtruth)
    G_whole_part = target_is_part ? options.diagnostic_groundtruth->inverse() : *options.diagnostic_groundtruth;
  RegistrationResult r;
  int best = -1;
  double best_score = -1, best_fitness = 0, best_rmse = 0;
  std::ostringstream hyp_text;
  for (std::size_t h = 0; h < ransac.hypotheses.size(); ++h) {
    const Eigen::Isometry3d T_whole_part = ransac.hypotheses[h].T_target_source;
    Eigen::Isometry3d T_ts = target_is_part ? T_whole_part.inverse() : T_whole_part;
    if (options.verify_iterations > 0) T_ts = icp(source, target, T_ts, verify).transform;
    // Fitness within the RANSAC distance; the choice by the truncated score within one voxel.
    const Eigen::Isometry3d T_wp = target_is_part ? T_ts.inverse() : T_ts;
    const AlignmentQuality loose = evaluate_alignment(part_cloud, whole_cloud, T_wp, tau);
    const AlignmentQuality tight = evaluate_alignment(part_cloud, whole_cloud, T_wp, options.voxel_size);
    if (tight.score > best_score) {
      best = static_cast<int>(h);
      best_score = tight.score;
      best_fitness = loose.fitness;
      best_rmse = loose.inlier_rmse;
      r.transform = T_ts;
    }
    if (options.diagnostic_groundtruth) {
      const Eigen::Isometry3d& G = *options.diagnostic_groundtruth;
      hyp_text << (h ? ", " : "") << ransac.hypotheses[h].inliers << "/" << std::setprecision(3) << loose.fitness << "/"
               << tight.score / static_cast<double>(part_cloud.points->size())
               << (rotation_error_deg(T_ts, G) < 5 && translation_error(T_ts, G) < 2 * tau ? " ok" : " wrong");
    }
  }
  r.correspondences = matches.size();
  r.inliers = best >= 0 ? static_cast<std::size_t>(ransac.hypotheses[best].inliers) : 0;
  r.iterations = ransac.iterations;
  r.fitness = best_fitness;
  r.inlier_rmse = best_rmse;
  r.converged = best >= 0 && static_cast<int>(r.inliers) >= options.min_inliers && r.fitness >= options.min_fitness;

  std::ostringstream msg;
  msg << part.xyz.size() << "/" << whole.xyz.size() << " keypoints (" << (target_is_part ? "target" : "source")
      << " is the partial cloud), " << matches.size() << " matches" << (by_label ? " within labels" : "") << ", "
      << ransac.iterations << " RANSAC samples (" << ransac.scored << " scored), " << ransac.hypotheses.size()
      << " hypotheses, best " << r.inliers << " inliers, fitness " << r.fitness;
  if (G_whole_part) {
    std::vector<std::pair<float, bool>> ranked;
    for (const PointMatch& m : matches)
      ranked.emplace_back(
          m.distance,
          (*G_whole_part * part.xyz[m.source].cast<double>() - whole.xyz[m.target].cast<double>()).norm() < tau);
    std::sort(ranked.begin(), ranked.end());
    int good = 0, good_quarter = 0;
    for (std::size_t i = 0; i < ranked.size(); ++i) {
      good += ranked[i].second;
      if (i < ranked.size() / 4) good_quarter += ranked[i].second;
    }
    msg << "; true matches " << good << "/" << matches.size() << " (" << good_quarter
        << " in the best quarter); hypotheses (inliers/fitness/score per point) " << hyp_text.str();
  }
  r.message = msg.str();
  if (!r.converged) {
    if (best < 0)
      r.message = "no consistent hypothesis: " + r.message;
    else if (static_cast<int>(r.inliers) < options.min_inliers)
      r.message = "too few inliers (" + std::to_string(r.inliers) + " < " + std::to_string(options.min_inliers) +
                  "): " + r.message;
    else
      r.message = "fitness " + std::to_string(r.fitness) + " below min_fitness " + std::to_string(options.min_fitness) +
                  ": " + r.message;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace mspipe::registration
