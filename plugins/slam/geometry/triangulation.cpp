#include "geometry/triangulation.hpp"

#include <cmath>

#include <Eigen/SVD>

namespace mspipe::slam {

bool triangulate_dlt(const Eigen::Matrix3d& K, const Eigen::Isometry3d& T_c1_w, const Eigen::Isometry3d& T_c2_w,
                     const Eigen::Vector2d& x1, const Eigen::Vector2d& x2, Eigen::Vector3d* X_w) {
  // Normalised image coordinates condition the 4x4 system far better than
  // pixels (entries of order 1 instead of 1e2..1e5).
  const Eigen::Matrix3d K_inv = K.inverse();
  const Eigen::Vector3d n1 = K_inv * x1.homogeneous();
  const Eigen::Vector3d n2 = K_inv * x2.homogeneous();
  const Eigen::Matrix<double, 3, 4> P1 = T_c1_w.matrix().topRows<3>();
  const Eigen::Matrix<double, 3, 4> P2 = T_c2_w.matrix().topRows<3>();
  Eigen::Matrix4d A;
  A.row(0) = n1.x() / n1.z() * P1.row(2) - P1.row(0);
  A.row(1) = n1.y() / n1.z() * P1.row(2) - P1.row(1);
  A.row(2) = n2.x() / n2.z() * P2.row(2) - P2.row(0);
  A.row(3) = n2.y() / n2.z() * P2.row(2) - P2.row(1);
  if (!A.allFinite()) return false;
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  // A vanishing homogeneous coordinate is a point at infinity (parallel rays).
  if (!(std::abs(X(3)) > 1e-12 * X.head<3>().norm())) return false;
  const Eigen::Vector3d p = X.head<3>() / X(3);
  if (!p.allFinite()) return false;
  *X_w = p;
  return true;
}

double parallax_cosine(const Eigen::Isometry3d& T_c1_w, const Eigen::Isometry3d& T_c2_w, const Eigen::Vector3d& X_w) {
  const Eigen::Vector3d centre1 = T_c1_w.inverse().translation();
  const Eigen::Vector3d centre2 = T_c2_w.inverse().translation();
  const Eigen::Vector3d ray1 = X_w - centre1, ray2 = X_w - centre2;
  const double norms = ray1.norm() * ray2.norm();
  if (!(norms > 0)) return 1.0;  // the point sits on a camera centre: no parallax
  return ray1.dot(ray2) / norms;
}

namespace {

/// Squared reprojection error in pixels, or a negative value when the point
/// is not in front of the camera.
double squared_reprojection_error(const Eigen::Matrix3d& K, const Eigen::Isometry3d& T_c_w, const Eigen::Vector3d& X_w,
                                  const Eigen::Vector2d& x) {
  const Eigen::Vector3d p = T_c_w * X_w;
  if (!(p.z() > 0)) return -1.0;
  const Eigen::Vector3d projected = K * p;
  return (projected.head<2>() / projected.z() - x).squaredNorm();
}

}  // namespace

bool accept_triangulated(const Eigen::Matrix3d& K, const Eigen::Isometry3d& T_c1_w, const Eigen::Isometry3d& T_c2_w,
                         const Eigen::Vector2d& x1, const Eigen::Vector2d& x2, const Eigen::Vector3d& X_w,
                         double sigma2_1, double sigma2_2, const TriangulationCheck& check) {
  if (!X_w.allFinite() || !(sigma2_1 > 0) || !(sigma2_2 > 0)) return false;
  if (!(parallax_cosine(T_c1_w, T_c2_w, X_w) < check.min_parallax_cos)) return false;
  const double e1 = squared_reprojection_error(K, T_c1_w, X_w, x1);
  if (e1 < 0 || e1 > check.chi2_threshold * sigma2_1) return false;
  const double e2 = squared_reprojection_error(K, T_c2_w, X_w, x2);
  if (e2 < 0 || e2 > check.chi2_threshold * sigma2_2) return false;
  if (check.scale_consistency_factor > 0) {
    const double d1 = (X_w - T_c1_w.inverse().translation()).norm();
    const double d2 = (X_w - T_c2_w.inverse().translation()).norm();
    if (!(d1 > 0) || !(d2 > 0)) return false;
    const double distance_ratio = d2 / d1;
    const double scale_ratio = std::sqrt(sigma2_1 / sigma2_2);
    const double f = check.scale_consistency_factor;
    if (distance_ratio * f < scale_ratio || distance_ratio > scale_ratio * f) return false;
  }
  return true;
}

}  // namespace mspipe::slam
