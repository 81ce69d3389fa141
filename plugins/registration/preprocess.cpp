// Cloud preprocessing (see preprocess.hpp). PCL filters and normal estimation live here only.
#include "preprocess.hpp"

#include <cmath>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/surface/mls.h>

#include "worker_threads.hpp"

namespace mspipe::registration {
namespace {

struct VoxelKeyHash {
  std::size_t operator()(const Eigen::Vector3i& k) const {
    return (static_cast<std::size_t>(k.x()) * 73856093u) ^ (static_cast<std::size_t>(k.y()) * 19349663u) ^
           (static_cast<std::size_t>(k.z()) * 83492791u);
  }
};

PointCloud with_points(const PointCloud& like, PointCloud::Cloud::Ptr points, std::vector<std::uint16_t> labels) {
  PointCloud out;
  out.timestamp = like.timestamp;
  out.frame = like.frame;
  out.unit = like.unit;
  out.has_normals = like.has_normals;
  points->width = static_cast<std::uint32_t>(points->size());
  points->height = 1;
  points->is_dense = true;
  out.points = std::move(points);
  out.labels = std::move(labels);
  return out;
}

}  // namespace

std::string PreprocessOptions::validate() const {
  if (!(voxel_size >= 0) || !std::isfinite(voxel_size)) return "voxel_size must be >= 0";
  if (outlier_neighbours < 0) return "outlier_neighbours must be >= 0";
  if (outlier_neighbours > 0 && !(outlier_std_ratio > 0)) return "outlier_std_ratio must be > 0";
  if (!(normal_radius >= 0)) return "normal_radius must be >= 0";
  if (!(smoothing_radius >= 0)) return "smoothing_radius must be >= 0";
  if (estimate_normals && normal_radius == 0 && voxel_size == 0)
    return "normal_radius or voxel_size must be set to estimate normals";
  if (!viewpoint.allFinite()) return "viewpoint must be finite";
  return {};
}

PointCloud voxel_downsample(const PointCloud& cloud, double voxel_size) {
  if (!(voxel_size > 0)) return cloud;
  struct Cell {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
    std::unordered_map<std::uint16_t, int> votes;
    int count = 0;
    std::size_t order = 0;
  };
  const bool labelled = cloud.labels.size() == cloud.points->size();
  std::unordered_map<Eigen::Vector3i, Cell, VoxelKeyHash> cells;
  cells.reserve(cloud.points->size() / 4 + 1);
  for (std::size_t i = 0; i < cloud.points->size(); ++i) {
    const auto& p = (*cloud.points)[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const Eigen::Vector3d v(p.x, p.y, p.z);
    const Eigen::Vector3i key = (v / voxel_size).array().floor().cast<int>();
    auto [it, inserted] = cells.try_emplace(key);
    Cell& c = it->second;
    if (inserted) c.order = cells.size();
    c.sum += v;
    if (std::isfinite(p.normal_x)) c.normal += Eigen::Vector3d(p.normal_x, p.normal_y, p.normal_z);
    c.rgb += Eigen::Vector3d(p.r, p.g, p.b);
    if (labelled) ++c.votes[cloud.labels[i]];
    ++c.count;
  }
  // Deterministic output order: first-seen voxel first.
  std::vector<const Cell*> ordered(cells.size());
  for (const auto& kv : cells) ordered[kv.second.order - 1] = &kv.second;
  auto points = std::make_shared<PointCloud::Cloud>();
  points->resize(ordered.size());
  std::vector<std::uint16_t> labels;
  if (labelled) labels.resize(ordered.size());
  for (std::size_t i = 0; i < ordered.size(); ++i) {
    const Cell& c = *ordered[i];
    auto& p = (*points)[i];
    const Eigen::Vector3d m = c.sum / c.count;
    p.x = static_cast<float>(m.x());
    p.y = static_cast<float>(m.y());
    p.z = static_cast<float>(m.z());
    const Eigen::Vector3d n = c.normal.norm() > 0 ? Eigen::Vector3d(c.normal.normalized()) : Eigen::Vector3d::Zero();
    p.normal_x = static_cast<float>(n.x());
    p.normal_y = static_cast<float>(n.y());
    p.normal_z = static_cast<float>(n.z());
    const Eigen::Vector3d rgb = c.rgb / c.count;
    p.r = static_cast<std::uint8_t>(rgb.x() + 0.5);
    p.g = static_cast<std::uint8_t>(rgb.y() + 0.5);
    p.b = static_cast<std::uint8_t>(rgb.z() + 0.5);
    if (labelled) {
      int best = -1;
      for (const auto& [label, votes] : c.votes)
        if (votes > best || (votes == best && label < labels[i])) {
          best = votes;
          labels[i] = label;
        }
    }
  }
  return with_points(cloud, points, std::move(labels));
}

PointCloud remove_statistical_outliers(const PointCloud& cloud, int neighbours, double std_ratio) {
  if (neighbours <= 0 || cloud.points->size() <= static_cast<std::size_t>(neighbours)) return cloud;
  pcl::StatisticalOutlierRemoval<PointCloud::Point> sor;
  sor.setInputCloud(cloud.points);
  sor.setMeanK(neighbours);
  sor.setStddevMulThresh(std_ratio);
  pcl::Indices kept;
  sor.filter(kept);
  auto points = std::make_shared<PointCloud::Cloud>();
  points->reserve(kept.size());
  std::vector<std::uint16_t> labels;
  const bool labelled = cloud.labels.size() == cloud.points->size();
  for (const auto i : kept) {
    points->push_back((*cloud.points)[i]);
    if (labelled) labels.push_back(cloud.labels[i]);
  }
  return with_points(cloud, points, std::move(labels));
}

PointCloud smooth_mls(const PointCloud& cloud, double radius) {
  if (!(radius > 0) || cloud.points->empty()) return cloud;
  pcl::MovingLeastSquares<PointCloud::Point, PointCloud::Point> mls;
  mls.setInputCloud(cloud.points);
  mls.setSearchRadius(radius);
  mls.setPolynomialOrder(2);
  mls.setComputeNormals(false);
  mls.setUpsamplingMethod(pcl::MovingLeastSquares<PointCloud::Point, PointCloud::Point>::NONE);
  auto points = std::make_shared<PointCloud::Cloud>();
  mls.process(*points);
  std::vector<std::uint16_t> labels;
  if (cloud.labels.size() == cloud.points->size()) {
    const auto indices = mls.getCorrespondingIndices();
    for (const auto i : indices->indices) labels.push_back(cloud.labels[i]);
    if (labels.size() != points->size()) labels.clear();
  }
  return with_points(cloud, points, std::move(labels));
}

PointCloud estimate_normals(const PointCloud& cloud, double radius, const Eigen::Vector3d& viewpoint,
                            std::size_t* dropped) {
  pcl::NormalEstimationOMP<PointCloud::Point, pcl::Normal> ne;
  ne.setInputCloud(cloud.points);
  ne.setRadiusSearch(radius);
  ne.setViewPoint(static_cast<float>(viewpoint.x()), static_cast<float>(viewpoint.y()),
                  static_cast<float>(viewpoint.z()));
  ne.setNumberOfThreads(worker_threads(cloud.points->size()));
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  auto points = std::make_shared<PointCloud::Cloud>();
  points->reserve(cloud.points->size());
  std::vector<std::uint16_t> labels;
  const bool labelled = cloud.labels.size() == cloud.points->size();
  std::size_t bad = 0;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const auto& n = normals[i];
    if (!std::isfinite(n.normal_x) || !std::isfinite(n.normal_y) || !std::isfinite(n.normal_z)) {
      ++bad;
      continue;
    }
    auto p = (*cloud.points)[i];
    p.normal_x = n.normal_x;
    p.normal_y = n.normal_y;
    p.normal_z = n.normal_z;
    p.curvature = n.curvature;
    points->push_back(p);
    if (labelled) labels.push_back(cloud.labels[i]);
  }
  if (dropped) *dropped = bad;
  PointCloud out = with_points(cloud, points, std::move(labels));
  out.has_normals = true;
  return out;
}

PreprocessResult preprocess(const PointCloud& cloud, const PreprocessOptions& options) {
  if (const auto problem = options.validate(); !problem.empty()) throw std::invalid_argument(problem);
  PreprocessResult r;
  r.input_points = cloud.points->size();
  PointCloud current = voxel_downsample(cloud, options.voxel_size);
  r.after_voxel = current.points->size();
  current = remove_statistical_outliers(current, options.outlier_neighbours, options.outlier_std_ratio);
  r.after_outliers = current.points->size();
  current = smooth_mls(current, options.smoothing_radius);
  if (options.estimate_normals || !cloud.has_normals) {
    const double radius = options.normal_radius > 0 ? options.normal_radius : 2.0 * options.voxel_size;
    if (!(radius > 0)) throw std::invalid_argument("normal_radius or voxel_size must be set to estimate normals");
    current = estimate_normals(current, radius, options.viewpoint, &r.without_normal);
  }
  r.cloud = std::move(current);
  return r;
}

}  // namespace mspipe::registration
