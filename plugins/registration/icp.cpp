// ICP and the alignment quality measure (see icp.hpp, registration_result.hpp).
// PCL's ICP and k-d tree templates are instantiated here only.
#include "icp.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include <pcl/common/transforms.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/registration/icp.h>

namespace mspipe::registration {
namespace {

using Point = PointCloud::Point;

// Exposes the iteration count PCL keeps protected.
template <class Base>
class CountingIcp : public Base {
 public:
  int iterations() const { return this->nr_iterations_; }
};

const char* stop_reason(pcl::registration::DefaultConvergenceCriteria<float>::ConvergenceState state) {
  using S = pcl::registration::DefaultConvergenceCriteria<float>::ConvergenceState;
  switch (state) {
    case S::CONVERGENCE_CRITERIA_NOT_CONVERGED:
      return "not converged";
    case S::CONVERGENCE_CRITERIA_ITERATIONS:
      return "iteration limit reached";
    case S::CONVERGENCE_CRITERIA_TRANSFORM:
      return "update below the tolerances";
    case S::CONVERGENCE_CRITERIA_ABS_MSE:
      return "absolute MSE below the tolerance";
    case S::CONVERGENCE_CRITERIA_REL_MSE:
      return "relative MSE change below the tolerance";
    case S::CONVERGENCE_CRITERIA_NO_CORRESPONDENCES:
      return "no correspondences";
    case S::CONVERGENCE_CRITERIA_FAILURE_AFTER_MAX_ITERATIONS:
      return "failure after the iteration limit";
  }
  return "unknown";
}

template <class Icp>
RegistrationResult run(Icp& icp, const PointCloud& source, const PointCloud& target, const Eigen::Isometry3d& init,
                       const IcpOptions& o) {
  icp.setInputSource(source.points);
  icp.setInputTarget(target.points);
  icp.setMaxCorrespondenceDistance(o.max_correspondence_distance);
  icp.setMaximumIterations(o.max_iterations);
  icp.setTransformationEpsilon(o.translation_tolerance * o.translation_tolerance);
  icp.setTransformationRotationEpsilon(std::cos(o.rotation_tolerance_deg * M_PI / 180.0));
  icp.setEuclideanFitnessEpsilon(o.relative_mse_tolerance);
  PointCloud::Cloud aligned;
  icp.align(aligned, init.matrix().cast<float>());
  RegistrationResult r;
  r.transform.matrix() = icp.getFinalTransformation().template cast<double>();
  // Re-orthonormalise the float estimate.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r.transform.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  r.transform.linear() = svd.matrixU() * svd.matrixV().transpose();
  r.iterations = icp.iterations();
  const auto state = icp.getConvergeCriteria()->getConvergenceState();
  using S = pcl::registration::DefaultConvergenceCriteria<float>::ConvergenceState;
  const bool met = state == S::CONVERGENCE_CRITERIA_TRANSFORM || state == S::CONVERGENCE_CRITERIA_ABS_MSE ||
                   state == S::CONVERGENCE_CRITERIA_REL_MSE;
  const double inlier_distance = o.inlier_distance > 0 ? o.inlier_distance : o.max_correspondence_distance;
  const AlignmentQuality q = evaluate_alignment(source, target, r.transform, inlier_distance);
  r.fitness = q.fitness;
  r.inlier_rmse = q.inlier_rmse;
  r.inliers = q.inliers;
  r.correspondences = source.points->size();
  r.message = stop_reason(state);
  r.converged = met && q.fitness >= o.min_fitness;
  if (met && q.fitness < o.min_fitness)
    r.message = "fitness " + std::to_string(q.fitness) + " below min_fitness " + std::to_string(o.min_fitness);
  return r;
}

}  // namespace

std::optional<IcpMethod> parse_icp_method(const std::string& name) {
  if (name == "point_to_plane") return IcpMethod::kPointToPlane;
  if (name == "point_to_point") return IcpMethod::kPointToPoint;
  return std::nullopt;
}

std::optional<std::string> IcpOptions::validate() const {
  if (!(max_correspondence_distance > 0)) return "max_correspondence_distance must be > 0";
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (!(translation_tolerance >= 0) || !(rotation_tolerance_deg >= 0) || !(relative_mse_tolerance >= 0))
    return "tolerances must be >= 0";
  if (!(inlier_distance >= 0)) return "inlier_distance must be >= 0";
  if (!(min_fitness >= 0 && min_fitness <= 1)) return "min_fitness must be in [0, 1]";
  return std::nullopt;
}

RegistrationResult icp(const PointCloud& source, const PointCloud& target, const Eigen::Isometry3d& init,
                       const IcpOptions& options) {
  if (const auto problem = options.validate()) throw std::invalid_argument(*problem);
  if (source.unit != target.unit)
    throw std::invalid_argument("source unit '" + source.unit + "' differs from target unit '" + target.unit + "'");
  if (source.points->empty() || target.points->empty()) throw std::invalid_argument("ICP needs non-empty clouds");
  const auto start = std::chrono::steady_clock::now();
  RegistrationResult r;
  const PointCloud& moving = options.partial_target ? target : source;
  const PointCloud& fixed = options.partial_target ? source : target;
  const Eigen::Isometry3d start_pose = options.partial_target ? init.inverse() : init;
  if (options.method == IcpMethod::kPointToPlane) {
    if (!fixed.has_normals)
      throw std::invalid_argument(std::string("point-to-plane ICP needs ") +
                                  (options.partial_target ? "source" : "target") + " normals (preprocess it)");
    CountingIcp<pcl::IterativeClosestPointWithNormals<Point, Point>> icp;
    r = run(icp, moving, fixed, start_pose, options);
  } else {
    CountingIcp<pcl::IterativeClosestPoint<Point, Point>> icp;
    r = run(icp, moving, fixed, start_pose, options);
  }
  if (options.partial_target) r.transform = r.transform.inverse();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

AlignmentQuality evaluate_alignment(const PointCloud& source, const PointCloud& target, const Eigen::Isometry3d& T,
                                    double max_distance) {
  AlignmentQuality q;
  if (source.points->empty() || target.points->empty()) return q;
  pcl::KdTreeFLANN<Point> tree;
  tree.setInputCloud(target.points);
  const Eigen::Isometry3f Tf(T.matrix().cast<float>());
  pcl::Indices idx(1);
  std::vector<float> d2(1);
  double sum = 0;
  const double max2 = max_distance * max_distance;
  for (const auto& p : source.points->points) {
    Point moved = p;
    moved.getVector3fMap() = Tf * p.getVector3fMap();
    if (tree.nearestKSearch(moved, 1, idx, d2) == 1 && d2[0] <= max2) {
      ++q.inliers;
      sum += d2[0];
    }
  }
  q.fitness = static_cast<double>(q.inliers) / static_cast<double>(source.points->size());
  q.inlier_rmse = q.inliers > 0 ? std::sqrt(sum / static_cast<double>(q.inliers)) : 0.0;
  return q;
}

}  // namespace mspipe::registration
