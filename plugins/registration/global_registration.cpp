// Global registration (see global_registration.hpp). The PCL keypoint, feature
// and correspondence-rejection templates are instantiated here only.
#include "global_registration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>
#include <vector>

#include <pcl/common/io.h>
#include <pcl/common/transforms.h>
#include <pcl/features/fpfh_omp.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/keypoints/iss_3d.h>
#include <pcl/registration/correspondence_rejection_one_to_one.h>
#include <pcl/registration/correspondence_rejection_sample_consensus.h>
#include <pcl/registration/correspondence_rejection_surface_normal.h>
#include <pcl/registration/transformation_estimation_svd.h>

namespace mspipe::registration {
namespace {

using Xyz = pcl::PointCloud<pcl::PointXYZ>;
using Normals = pcl::PointCloud<pcl::Normal>;
using Features = pcl::PointCloud<pcl::FPFHSignature33>;

struct Described {
  Xyz::Ptr all_xyz{new Xyz};
  Normals::Ptr all_normals{new Normals};
  std::vector<int> keypoints;  // indices into the cloud
  Xyz::Ptr xyz{new Xyz};       // keypoint positions
  Normals::Ptr normals{new Normals};
  Features::Ptr features{new Features};
  std::vector<std::uint16_t> labels;  // per keypoint (empty: unlabelled)
};

bool valid_feature(const pcl::FPFHSignature33& f) {
  float sum = 0;
  for (float h : f.histogram) {
    if (!std::isfinite(h)) return false;
    sum += h;
  }
  return sum > 0;
}

Described describe(const PointCloud& cloud, const GlobalOptions& o) {
  Described d;
  pcl::copyPointCloud(*cloud.points, *d.all_xyz);
  pcl::copyPointCloud(*cloud.points, *d.all_normals);
  std::vector<int> candidates;
  if (o.use_iss) {
    pcl::ISSKeypoint3D<pcl::PointXYZ, pcl::PointXYZ> iss;
    iss.setInputCloud(d.all_xyz);
    iss.setSalientRadius(o.iss_salient_factor * o.voxel_size);
    iss.setNonMaxRadius(o.iss_non_max_factor * o.voxel_size);
    iss.setThreshold21(0.975);
    iss.setThreshold32(0.975);
    iss.setMinNeighbors(5);
    iss.setNumberOfThreads(2);
    Xyz keypoints;
    iss.compute(keypoints);
    if (const auto indices = iss.getKeypointsIndices())
      candidates.assign(indices->indices.begin(), indices->indices.end());
  }
  if (static_cast<int>(candidates.size()) < o.min_keypoints) {
    candidates.resize(cloud.points->size());
    for (std::size_t i = 0; i < candidates.size(); ++i) candidates[i] = static_cast<int>(i);
  }
  Xyz::Ptr kp_xyz(new Xyz);
  for (int i : candidates) kp_xyz->push_back((*d.all_xyz)[i]);
  pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fpfh;
  fpfh.setInputCloud(kp_xyz);
  fpfh.setSearchSurface(d.all_xyz);
  fpfh.setInputNormals(d.all_normals);
  fpfh.setRadiusSearch(o.fpfh_radius_factor * o.voxel_size);
  fpfh.setNumberOfThreads(2);
  Features features;
  fpfh.compute(features);
  const bool labelled = cloud.labels.size() == cloud.points->size();
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    if (!valid_feature(features[k])) continue;
    const int i = candidates[k];
    d.keypoints.push_back(i);
    d.xyz->push_back((*d.all_xyz)[i]);
    d.normals->push_back((*d.all_normals)[i]);
    d.features->push_back(features[k]);
    if (labelled) d.labels.push_back(cloud.labels[i]);
  }
  return d;
}

// Feature-space nearest neighbours, per label group when `by_label`: from
// every source keypoint into the target and from every target keypoint into
// the source (a partial view's points all have a counterpart in a complete
// model, not the reverse); `mutual` keeps the pairs found in both directions.
pcl::Correspondences match(const Described& src, const Described& tgt, bool by_label, bool mutual) {
  std::map<int, std::vector<int>> src_groups, tgt_groups;  // label (or -1) -> keypoint indices
  for (std::size_t k = 0; k < src.features->size(); ++k) src_groups[by_label ? src.labels[k] : -1].push_back(int(k));
  for (std::size_t k = 0; k < tgt.features->size(); ++k) tgt_groups[by_label ? tgt.labels[k] : -1].push_back(int(k));
  pcl::Correspondences out;
  for (const auto& [label, src_members] : src_groups) {
    const auto t = tgt_groups.find(label);
    if (t == tgt_groups.end() || t->second.empty()) continue;
    const std::vector<int>& tgt_members = t->second;
    Features::Ptr tgt_f(new Features), src_f(new Features);
    for (int k : tgt_members) tgt_f->push_back((*tgt.features)[k]);
    for (int k : src_members) src_f->push_back((*src.features)[k]);
    pcl::KdTreeFLANN<pcl::FPFHSignature33> tgt_tree, src_tree;
    tgt_tree.setInputCloud(tgt_f);
    src_tree.setInputCloud(src_f);
    pcl::Indices idx(1);
    std::vector<float> dist(1);
    std::vector<int> src_to_tgt(src_members.size(), -1), tgt_to_src(tgt_members.size(), -1);
    std::vector<float> src_d(src_members.size()), tgt_d(tgt_members.size());
    for (std::size_t s = 0; s < src_members.size(); ++s)
      if (tgt_tree.nearestKSearch((*src_f)[s], 1, idx, dist) == 1) {
        src_to_tgt[s] = idx[0];
        src_d[s] = dist[0];
      }
    for (std::size_t k = 0; k < tgt_members.size(); ++k)
      if (src_tree.nearestKSearch((*tgt_f)[k], 1, idx, dist) == 1) {
        tgt_to_src[k] = idx[0];
        tgt_d[k] = dist[0];
      }
    for (std::size_t s = 0; s < src_members.size(); ++s) {
      const int k = src_to_tgt[s];
      if (k < 0) continue;
      const bool both = tgt_to_src[k] == static_cast<int>(s);
      if (!mutual || both) out.emplace_back(src_members[s], tgt_members[k], src_d[s]);
    }
    if (!mutual)
      for (std::size_t k = 0; k < tgt_members.size(); ++k) {
        const int s = tgt_to_src[k];
        if (s >= 0 && src_to_tgt[s] != static_cast<int>(k)) out.emplace_back(src_members[s], tgt_members[k], tgt_d[k]);
      }
  }
  return out;
}

}  // namespace

std::optional<std::string> GlobalOptions::validate() const {
  if (!(voxel_size > 0)) return "voxel_size must be > 0";
  if (!(iss_salient_factor > 0) || !(iss_non_max_factor > 0)) return "ISS radius factors must be > 0";
  if (!(fpfh_radius_factor > 0)) return "fpfh_radius_factor must be > 0";
  if (!(ransac_distance_factor > 0)) return "ransac_distance_factor must be > 0";
  if (ransac_iterations < 1) return "ransac_iterations must be >= 1";
  if (!(normal_max_angle_deg >= 0 && normal_max_angle_deg <= 180)) return "normal_max_angle_deg must be in [0, 180]";
  if (min_inliers < 3) return "min_inliers must be >= 3";
  if (min_keypoints < 0) return "min_keypoints must be >= 0";
  return std::nullopt;
}

RegistrationResult global_registration(const PointCloud& source, const PointCloud& target,
                                       const GlobalOptions& options) {
  if (const auto problem = options.validate()) throw std::invalid_argument(*problem);
  if (!source.has_normals || !target.has_normals)
    throw std::invalid_argument("global registration needs normals on both clouds (preprocess them)");
  if (source.unit != target.unit)
    throw std::invalid_argument("source unit '" + source.unit + "' differs from target unit '" + target.unit + "'");
  const auto start = std::chrono::steady_clock::now();
  RegistrationResult r;
  const Described src = describe(source, options);
  const Described tgt = describe(target, options);
  const bool by_label = options.use_labels && !src.labels.empty() && !tgt.labels.empty();
  const pcl::CorrespondencesPtr matches(new pcl::Correspondences(match(src, tgt, by_label, options.mutual)));
  r.correspondences = matches->size();

  pcl::CorrespondencesPtr unique(new pcl::Correspondences);
  // One-to-one on the target side (PCL), then on the source side: PCL's RANSAC
  // model keys correspondences by source index, so a source point may appear once only.
  pcl::Correspondences unique_target;
  pcl::registration::CorrespondenceRejectorOneToOne one_to_one;
  one_to_one.getRemainingCorrespondences(*matches, unique_target);
  std::sort(unique_target.begin(), unique_target.end(),
            [](const pcl::Correspondence& a, const pcl::Correspondence& b) { return a.distance < b.distance; });
  std::vector<bool> used(src.xyz->size(), false);
  for (const auto& c : unique_target)
    if (!used[c.index_query]) {
      used[c.index_query] = true;
      unique->push_back(c);
    }

  const double inlier_distance = options.ransac_distance_factor * options.voxel_size;
  pcl::CorrespondencesPtr consensus(new pcl::Correspondences);
  Eigen::Matrix4f T_ransac = Eigen::Matrix4f::Identity();
  if (unique->size() >= 3) {
    pcl::registration::CorrespondenceRejectorSampleConsensus<pcl::PointXYZ> ransac;
    ransac.setInputSource(src.xyz);
    ransac.setInputTarget(tgt.xyz);
    ransac.setInlierThreshold(inlier_distance);
    ransac.setMaximumIterations(options.ransac_iterations);
    ransac.setRefineModel(false);
    ransac.getRemainingCorrespondences(*unique, *consensus);
    T_ransac = ransac.getBestTransformation();
  }

  pcl::Correspondences agreeing = *consensus;
  if (options.normal_max_angle_deg > 0 && consensus->size() >= 3) {
    // In the RANSAC frame, so that any initial rotation is allowed. PCL's rejector takes the cosine.
    Xyz::Ptr moved_xyz(new Xyz);
    Normals::Ptr moved_normals(new Normals);
    pcl::PointCloud<pcl::PointNormal> with_normals, moved;
    pcl::concatenateFields(*src.xyz, *src.normals, with_normals);
    pcl::transformPointCloudWithNormals(with_normals, moved, T_ransac);
    pcl::copyPointCloud(moved, *moved_xyz);
    pcl::copyPointCloud(moved, *moved_normals);
    pcl::registration::CorrespondenceRejectorSurfaceNormal normal_rejector;
    normal_rejector.initializeDataContainer<pcl::PointXYZ, pcl::Normal>();
    normal_rejector.setInputSource<pcl::PointXYZ>(moved_xyz);
    normal_rejector.setInputNormals<pcl::PointXYZ, pcl::Normal>(moved_normals);
    normal_rejector.setInputTarget<pcl::PointXYZ>(tgt.xyz);
    normal_rejector.setTargetNormals<pcl::PointXYZ, pcl::Normal>(tgt.normals);
    normal_rejector.setThreshold(std::cos(options.normal_max_angle_deg * M_PI / 180.0));
    normal_rejector.getRemainingCorrespondences(*consensus, agreeing);
  }
  r.inliers = agreeing.size();
  std::string diagnostics;
  if (options.diagnostic_groundtruth) {
    const Eigen::Isometry3f G(options.diagnostic_groundtruth->matrix().cast<float>());
    auto true_share = [&](const pcl::Correspondences& c) {
      std::size_t good = 0;
      for (const auto& m : c)
        if ((G * (*src.xyz)[m.index_query].getVector3fMap() - (*tgt.xyz)[m.index_match].getVector3fMap()).norm() <
            inlier_distance)
          ++good;
      return std::to_string(good) + "/" + std::to_string(c.size());
    };
    diagnostics = "; true matches: " + true_share(*matches) + " matched, " + true_share(*unique) + " one-to-one, " +
                  true_share(*consensus) + " RANSAC, " + true_share(agreeing) + " final";
  }

  Eigen::Matrix4f T = T_ransac;
  if (agreeing.size() >= 3) {
    pcl::registration::TransformationEstimationSVD<pcl::PointXYZ, pcl::PointXYZ> svd;
    svd.estimateRigidTransformation(*src.xyz, *tgt.xyz, agreeing, T);
  }
  r.transform.matrix() = T.cast<double>();
  r.iterations = options.ransac_iterations;
  const AlignmentQuality q = evaluate_alignment(source, target, r.transform, inlier_distance);
  r.fitness = q.fitness;
  r.inlier_rmse = q.inlier_rmse;
  r.converged = static_cast<int>(agreeing.size()) >= options.min_inliers;
  r.message = std::to_string(src.keypoints.size()) + "/" + std::to_string(tgt.keypoints.size()) + " keypoints, " +
              std::to_string(matches->size()) + " matches" + (by_label ? " (within labels)" : "") + ", " +
              std::to_string(unique->size()) + " one-to-one, " + std::to_string(consensus->size()) + " RANSAC, " +
              std::to_string(agreeing.size()) + " with agreeing normals" + diagnostics;
  if (!r.converged)
    r.message = "too few inliers (" + std::to_string(agreeing.size()) + " < " + std::to_string(options.min_inliers) +
                "): " + r.message;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace mspipe::registration
