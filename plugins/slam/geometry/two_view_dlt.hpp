// The pieces of the direct linear transforms for two-view models shared by
// the two-view initialiser and the epipolar filter's homography search:
// Hartley's normalisation and the equations one match gives.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace mspipe::slam {

/// Hartley's normalisation of a point set: T moves the centroid to the origin
/// and scales the mean distance from it to sqrt(2) (identity scale for
/// coincident points). `Points` is any range of Eigen::Vector2d.
template <typename Points>
Eigen::Matrix3d hartley_normalisation(const Points& points) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double count = 0;
  for (const Eigen::Vector2d& p : points) {
    centroid += p;
    count += 1;
  }
  if (count > 0) centroid /= count;
  double mean_distance = 0;
  for (const Eigen::Vector2d& p : points) mean_distance += (p - centroid).norm();
  if (count > 0) mean_distance /= count;
  const double s = mean_distance > 0 ? std::sqrt(2.0) / mean_distance : 1.0;
  Eigen::Matrix3d T;
  T << s, 0, -s * centroid.x(), 0, s, -s * centroid.y(), 0, 0, 1;
  return T;
}

/// The two equations of a match (x, y) -> (u, v) for b ~ H a, h row-major.
inline void homography_dlt_rows(double x, double y, double u, double v, Eigen::Matrix<double, 9, 1>& r1,
                                Eigen::Matrix<double, 9, 1>& r2) {
  r1 << 0, 0, 0, -x, -y, -1, v * x, v * y, v;
  r2 << x, y, 1, 0, 0, 0, -u * x, -u * y, -u;
}

/// The equation of a match (x, y) -> (u, v) for b^T F a = 0, f row-major.
inline Eigen::Matrix<double, 9, 1> fundamental_dlt_row(double x, double y, double u, double v) {
  Eigen::Matrix<double, 9, 1> r;
  r << u * x, u * y, u, v * x, v * y, v, x, y, 1;
  return r;
}

/// A 9-vector of a row-major 3x3 matrix (h or f above) as the matrix.
inline Eigen::Matrix3d row_major_3x3(const Eigen::Matrix<double, 9, 1>& v) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
}

/// The least-squares solution of A x = 0 with |x| = 1 from the normal matrix
/// A^T A (only its lower triangle is read), reshaped row-major.
inline Eigen::Matrix3d dlt_null_vector(const Eigen::Matrix<double, 9, 9>& AtA) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> solver(AtA);
  return row_major_3x3(solver.eigenvectors().col(0));  // eigenvalues ascend
}

}  // namespace mspipe::slam
