// ICP and the alignment quality measure (see icp.hpp, registration_result.hpp).
// PCL's k-d tree template over the payload's point type is instantiated here only.
#include "icp.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <pcl/kdtree/kdtree_flann.h>
#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "worker_threads.hpp"

namespace mspipe::registration {
namespace {

using Point = PointCloud::Point;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// The correspondence search is split into this many fixed blocks whose sums
// are added in order: the same result with any number of threads.
constexpr int kBlocks = 64;

struct BlockSums {
  Matrix6d H = Matrix6d::Zero();  // point-to-plane normal equations
  Vector6d g = Vector6d::Zero();
  double sse = 0;
  int count = 0;
  std::vector<Eigen::Vector3d> moved, matched;  // point-to-point pairs
};

bool finite_normal(const Point& p) {
  return std::isfinite(p.normal_x) && std::isfinite(p.normal_y) && std::isfinite(p.normal_z) &&
         (p.normal_x != 0 || p.normal_y != 0 || p.normal_z != 0);
}

}  // namespace

std::optional<IcpMethod> parse_icp_method(const std::string& name) {
  if (name == "point_to_plane") return IcpMethod::kPointToPlane;
  if (name == "point_to_point") return IcpMethod::kPointToPoint;
  return std::nullopt;
}

std::string IcpOptions::validate() const {
  auto bad = [](const std::string& field, double value, const std::string& bound) {
    return field + " = " + std::to_string(value) + " must be " + bound;
  };
  if (!(max_correspondence_distance > 0) || !std::isfinite(max_correspondence_distance))
    return bad("max_correspondence_distance", max_correspondence_distance, "> 0");
  if (max_iterations < 1) return bad("max_iterations", max_iterations, ">= 1");
  if (!(translation_tolerance >= 0)) return bad("translation_tolerance", translation_tolerance, ">= 0");
  if (!(rotation_tolerance_deg >= 0)) return bad("rotation_tolerance_deg", rotation_tolerance_deg, ">= 0");
  if (!(relative_mse_tolerance >= 0)) return bad("relative_mse_tolerance", relative_mse_tolerance, ">= 0");
  if (!(inlier_distance >= 0)) return bad("inlier_distance", inlier_distance, ">= 0");
  if (!(min_fitness >= 0 && min_fitness <= 1)) return bad("min_fitness", min_fitness, "in [0, 1]");
  return {};
}

RegistrationResult icp(const PointCloud& source, const PointCloud& target, const Eigen::Isometry3d& init,
                       const IcpOptions& options) {
  if (const auto problem = options.validate(); !problem.empty()) throw std::invalid_argument("ICP: " + problem);
  if (source.unit != target.unit)
    throw std::invalid_argument("source unit '" + source.unit + "' differs from target unit '" + target.unit + "'");
  if (source.points->empty() || target.points->empty()) throw std::invalid_argument("ICP needs non-empty clouds");
  const bool plane = options.method == IcpMethod::kPointToPlane;
  const PointCloud& moving = options.partial_target ? target : source;
  const PointCloud& fixed = options.partial_target ? source : target;
  if (plane && !fixed.has_normals)
    throw std::invalid_argument(std::string("point-to-plane ICP needs ") +
                                (options.partial_target ? "source" : "target") + " normals (preprocess it)");
  const auto start = std::chrono::steady_clock::now();

  pcl::KdTreeFLANN<Point> tree;
  tree.setInputCloud(fixed.points);
  const Point* fixed_points = fixed.points->points.data();
  const std::vector<Point, Eigen::aligned_allocator<Point>>& moving_points = moving.points->points;
  const int n = static_cast<int>(moving_points.size());
  const double max2 = options.max_correspondence_distance * options.max_correspondence_distance;
  const double rot_tol = options.rotation_tolerance_deg * M_PI / 180.0;
  [[maybe_unused]] const int threads = worker_threads(moving_points.size());

  Eigen::Isometry3d T = options.partial_target ? init.inverse() : init;
  Eigen::Isometry3d one_ago = T, two_ago = T;  // the states after the last two updates
  std::vector<BlockSums> blocks(kBlocks);
  RegistrationResult r;
  std::string reason = "iteration limit reached";
  bool met = false;
  double previous_mse = -1;
  int iteration = 0;
  while (iteration < options.max_iterations) {
    ++iteration;
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();
#pragma omp parallel for schedule(dynamic) num_threads(threads) if (threads > 1)
    for (int b = 0; b < kBlocks; ++b) {
      BlockSums& s = blocks[b];
      s = BlockSums();
      pcl::Indices idx(1);
      std::vector<float> d2(1);
      Point query;
      const int begin = static_cast<int>(static_cast<long long>(n) * b / kBlocks);
      const int end = static_cast<int>(static_cast<long long>(n) * (b + 1) / kBlocks);
      for (int i = begin; i < end; ++i) {
        const Point& m = moving_points[i];
        const Eigen::Vector3d p = R * Eigen::Vector3d(m.x, m.y, m.z) + t;
        query.x = static_cast<float>(p.x());
        query.y = static_cast<float>(p.y());
        query.z = static_cast<float>(p.z());
        if (tree.nearestKSearch(query, 1, idx, d2) != 1 || d2[0] > max2) continue;
        const Point& f = fixed_points[idx[0]];
        const Eigen::Vector3d q(f.x, f.y, f.z);
        if (plane) {
          if (!finite_normal(f)) continue;
          const Eigen::Vector3d nq(f.normal_x, f.normal_y, f.normal_z);
          const double res = (p - q).dot(nq);
          Vector6d J;
          J << p.cross(nq), nq;  // d residual / d (rotation vector, translation), applied on the left
          s.H.selfadjointView<Eigen::Upper>().rankUpdate(J);
          s.g += J * res;
          s.sse += res * res;
        } else {
          s.moved.push_back(p);
          s.matched.push_back(q);
          s.sse += d2[0];
        }
        ++s.count;
      }
    }
    BlockSums total;
    for (const BlockSums& s : blocks) {
      total.H += s.H;
      total.g += s.g;
      total.sse += s.sse;
      total.count += s.count;
    }
    if (total.count < (plane ? 6 : 3)) {
      reason = "too few correspondences within max_correspondence_distance (" + std::to_string(total.count) + ")";
      break;
    }
    Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
    if (plane) {
      const Matrix6d H = total.H.selfadjointView<Eigen::Upper>();
      const Eigen::LDLT<Matrix6d> ldlt(H);
      if (ldlt.info() != Eigen::Success) {
        reason = "degenerate point-to-plane system";
        break;
      }
      const Vector6d x = ldlt.solve(-total.g);
      const Eigen::Vector3d w = x.head<3>();
      if (w.norm() > 0) delta.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
      delta.translation() = x.tail<3>();
    } else {
      Eigen::Matrix3Xd P(3, total.count), Q(3, total.count);
      int k = 0;
      for (const BlockSums& s : blocks)
        for (std::size_t j = 0; j < s.moved.size(); ++j, ++k) {
          P.col(k) = s.moved[j];
          Q.col(k) = s.matched[j];
        }
      delta.matrix() = Eigen::umeyama(P, Q, false);
    }
    T = delta * T;
    const double mse = total.sse / total.count;
    const double angle = Eigen::AngleAxisd(delta.linear()).angle();
    if (delta.translation().norm() < options.translation_tolerance && angle < rot_tol) {
      met = true;
      reason = "update below the tolerances";
      break;
    }
    if (previous_mse >= 0 && std::abs(previous_mse - mse) <= options.relative_mse_tolerance * previous_mse) {
      met = true;
      reason = "relative MSE change below the tolerance";
      break;
    }
    // Nearest-neighbour flips can make the iteration alternate between two states for ever: back within the
    // tolerances of the state two updates ago means no further progress.
    if (iteration >= 2) {
      const Eigen::Isometry3d back = T * two_ago.inverse();
      if (back.translation().norm() < std::max(options.translation_tolerance, 1e-12) &&
          Eigen::AngleAxisd(back.linear()).angle() < std::max(rot_tol, 1e-12)) {
        met = true;
        reason = "alternating between two states (converged)";
        break;
      }
    }
    two_ago = one_ago;
    one_ago = T;
    previous_mse = mse;
  }
  // Re-orthonormalise after the accumulated updates.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(T.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  T.linear() = svd.matrixU() * svd.matrixV().transpose();

  const double inlier_distance =
      options.inlier_distance > 0 ? options.inlier_distance : options.max_correspondence_distance;
  const AlignmentQuality q = evaluate_alignment(moving, fixed, T, inlier_distance);
  r.transform = options.partial_target ? T.inverse() : T;
  r.iterations = iteration;
  r.fitness = q.fitness;
  r.inlier_rmse = q.inlier_rmse;
  r.inliers = q.inliers;
  r.correspondences = moving_points.size();
  r.converged = met && q.fitness >= options.min_fitness;
  r.message = reason;
  if (met && q.fitness < options.min_fitness)
    r.message = "fitness " + std::to_string(q.fitness) + " below min_fitness " + std::to_string(options.min_fitness);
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
    if (tree.nearestKSearch(moved, 1, idx, d2) != 1 || d2[0] > max2) continue;
    ++q.inliers;
    sum += d2[0];
    const Point& t = (*target.points)[idx[0]];
    double e2 = d2[0];
    if (target.has_normals && finite_normal(t)) {
      const double e = (moved.getVector3fMap() - t.getVector3fMap()).dot(t.getNormalVector3fMap());
      e2 = e * e;
    }
    q.score += 1.0 - e2 / max2;
  }
  q.fitness = static_cast<double>(q.inliers) / static_cast<double>(source.points->size());
  q.inlier_rmse = q.inliers > 0 ? std::sqrt(sum / static_cast<double>(q.inliers)) : 0.0;
  return q;
}

}  // namespace mspipe::registration
