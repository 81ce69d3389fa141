#include "dynamic/homography_ransac.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <Eigen/Dense>

#include "dynamic/verdict_filter.hpp"
#include "geometry/random_sampling.hpp"
#include "geometry/two_view_dlt.hpp"

namespace mspipe::slam {

std::string HomographyRansacOptions::validate() const {
  if (!(threshold_px > 0)) return "threshold_px = " + format_option(threshold_px) + " must be > 0";
  if (!(confidence > 0 && confidence < 1)) return "confidence = " + format_option(confidence) + " must be in (0, 1)";
  if (max_iterations < 1) return "max_iterations = " + std::to_string(max_iterations) + " is below the minimum 1";
  return {};
}

namespace {

// The 4-point solution in normalised coordinates.
bool four_point_normalised(const std::array<Eigen::Vector2d, 4>& p0, const std::array<Eigen::Vector2d, 4>& p1,
                           Eigen::Matrix3d& H) {
  Eigen::Matrix<double, 9, 8> At;
  Eigen::Matrix<double, 9, 1> a, b;
  for (int i = 0; i < 4; ++i) {
    const auto k = static_cast<std::size_t>(i);
    homography_dlt_rows(p0[k].x(), p0[k].y(), p1[k].x(), p1[k].y(), a, b);
    At.col(2 * i) = a;
    At.col(2 * i + 1) = b;
  }
  // The last column of Q (A^T = QR) spans A's null space.
  const Eigen::HouseholderQR<Eigen::Matrix<double, 9, 8>> qr(At);
  const Eigen::Matrix<double, 9, 8>& R = qr.matrixQR();
  double rmax = 0, rmin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 8; ++i) {
    rmax = std::max(rmax, std::abs(R(i, i)));
    rmin = std::min(rmin, std::abs(R(i, i)));
  }
  if (!(rmin > 1e-8 * rmax)) return false;  // three (nearly) collinear points: no unique H
  const Eigen::Matrix<double, 9, 9> Q = qr.householderQ();
  H = row_major_3x3(Q.col(8));
  return true;
}

// Matches in structure-of-arrays form, in the order they are scored.
struct MatchArrays {
  std::vector<double> x0, y0, x1, y1;
  explicit MatchArrays(std::size_t n) : x0(n), y0(n), x1(n), y1(n) {}
};

bool is_inlier(const Eigen::Matrix3d& H, const MatchArrays& m, std::size_t i, double threshold2) {
  const double w = H(2, 0) * m.x0[i] + H(2, 1) * m.y0[i] + H(2, 2);
  if (!(std::abs(w) > 1e-12)) return false;
  const double u = (H(0, 0) * m.x0[i] + H(0, 1) * m.y0[i] + H(0, 2)) / w - m.x1[i];
  const double v = (H(1, 0) * m.x0[i] + H(1, 1) * m.y0[i] + H(1, 2)) / w - m.y1[i];
  return u * u + v * v <= threshold2;
}

// Inliers of H, or a number below `to_beat` as soon as more than
// n - to_beat - 1 matches are outliers (H cannot then have more than to_beat).
int count_inliers(const Eigen::Matrix3d& H, const MatchArrays& m, double threshold2, int to_beat) {
  const int n = static_cast<int>(m.x0.size());
  const int max_outliers = n - to_beat - 1;
  int outliers = 0;
  for (std::size_t i = 0; i < m.x0.size(); ++i)
    if (!is_inlier(H, m, i, threshold2) && ++outliers > max_outliers) return to_beat - 1;
  return n - outliers;
}

// The least-squares DLT (normalised coordinates) through H's inliers; false
// when there are fewer than 4 or the fit is degenerate.
bool refit_on_inliers(Eigen::Matrix3d& H, const MatchArrays& m, const MatchArrays& normalised,
                      const Eigen::Matrix3d& T0, const Eigen::Matrix3d& T1, double threshold2) {
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Matrix<double, 9, 1> a, b;
  int count = 0;
  for (std::size_t i = 0; i < m.x0.size(); ++i) {
    if (!is_inlier(H, m, i, threshold2)) continue;
    homography_dlt_rows(normalised.x0[i], normalised.y0[i], normalised.x1[i], normalised.y1[i], a, b);
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(a);
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(b);
    ++count;
  }
  if (count < 4) return false;
  const Eigen::Matrix3d refined = T1.inverse() * dlt_null_vector(AtA) * T0;  // rankUpdate filled the lower triangle
  const double norm = refined.norm();
  if (!(norm > 0) || !refined.allFinite()) return false;
  H = refined / norm;
  return true;
}

int iterations_for(double inlier_ratio, double confidence, int max_iterations) {
  if (inlier_ratio >= 1) return 1;
  const double miss = 1 - std::pow(inlier_ratio, 4);
  if (!(miss > 0)) return 1;
  const double k = std::ceil(std::log(1 - confidence) / std::log(miss));
  return std::isfinite(k) ? static_cast<int>(std::clamp(k, 1.0, static_cast<double>(max_iterations))) : max_iterations;
}

}  // namespace

bool four_point_homography(const std::array<Eigen::Vector2d, 4>& previous,
                           const std::array<Eigen::Vector2d, 4>& current, Eigen::Matrix3d& H) {
  const Eigen::Matrix3d T0 = hartley_normalisation(previous), T1 = hartley_normalisation(current);
  std::array<Eigen::Vector2d, 4> p0, p1;
  for (std::size_t i = 0; i < 4; ++i) {
    p0[i] = (T0 * previous[i].homogeneous()).hnormalized();
    p1[i] = (T1 * current[i].homogeneous()).hnormalized();
  }
  Eigen::Matrix3d Hn;
  if (!four_point_normalised(p0, p1, Hn)) return false;
  const Eigen::Matrix3d out = T1.inverse() * Hn * T0;
  H = out / out.norm();
  return true;
}

HomographyRansacResult homography_ransac(const std::vector<Eigen::Vector2d>& previous,
                                         const std::vector<Eigen::Vector2d>& current,
                                         const HomographyRansacOptions& options,
                                         const std::vector<Eigen::Matrix3d>& hypotheses) {
  if (previous.size() != current.size())
    throw std::invalid_argument("homography_ransac: " + std::to_string(previous.size()) + " previous and " +
                                std::to_string(current.size()) + " current pixels");
  if (std::string e = options.validate(); !e.empty()) throw std::invalid_argument("homography_ransac: " + e);
  HomographyRansacResult result;
  const int n = static_cast<int>(previous.size());
  if (n < 4) return result;
  const double threshold2 = options.threshold_px * options.threshold_px;

  // Scoring order: a fixed shuffle, so that an early abandon is not biased
  // by how the caller ordered the matches (e.g. along image rows).
  MinimalSetSampler sampler(options.seed);
  std::vector<std::size_t> order(previous.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  for (std::size_t i = order.size() - 1; i > 0; --i)
    std::swap(order[i], order[static_cast<std::size_t>(sampler.sample<1>(static_cast<int>(i) + 1)[0])]);
  const Eigen::Matrix3d T0 = hartley_normalisation(previous), T1 = hartley_normalisation(current);
  const Eigen::Matrix3d T1_inverse = T1.inverse();
  MatchArrays m(order.size()), normalised(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Eigen::Vector2d& a = previous[order[k]];
    const Eigen::Vector2d& b = current[order[k]];
    m.x0[k] = a.x();
    m.y0[k] = a.y();
    m.x1[k] = b.x();
    m.y1[k] = b.y();
    normalised.x0[k] = T0(0, 0) * a.x() + T0(0, 2);
    normalised.y0[k] = T0(1, 1) * a.y() + T0(1, 2);
    normalised.x1[k] = T1(0, 0) * b.x() + T1(0, 2);
    normalised.y1[k] = T1(1, 1) * b.y() + T1(1, 2);
  }

  int best = 0;
  auto consider = [&](const Eigen::Matrix3d& H, bool hypothesis) {
    const int inliers = count_inliers(H, m, threshold2, best);
    if (inliers <= best) return false;
    best = inliers;
    result.H = H / H.norm();
    result.from_hypothesis = hypothesis;
    for (int round = 0; round < 3; ++round) {
      Eigen::Matrix3d refined = result.H;
      if (!refit_on_inliers(refined, m, normalised, T0, T1, threshold2)) break;
      const int more = count_inliers(refined, m, threshold2, best);
      if (more <= best) break;
      best = more;
      result.H = refined;
    }
    return true;
  };
  for (const Eigen::Matrix3d& H : hypotheses)
    if (H.norm() > 0 && H.allFinite()) consider(H, true);

  int needed = best > 0 ? iterations_for(static_cast<double>(best) / n, options.confidence, options.max_iterations)
                        : options.max_iterations;
  std::array<Eigen::Vector2d, 4> s0, s1;
  Eigen::Matrix3d Hn;
  int it = 0;
  for (; it < needed; ++it) {
    const std::array<int, 4> set = sampler.sample<4>(n);
    for (std::size_t k = 0; k < 4; ++k) {
      const auto j = static_cast<std::size_t>(set[k]);
      s0[k] = {normalised.x0[j], normalised.y0[j]};
      s1[k] = {normalised.x1[j], normalised.y1[j]};
    }
    if (!four_point_normalised(s0, s1, Hn)) continue;
    if (consider(T1_inverse * Hn * T0, false))
      needed = iterations_for(static_cast<double>(best) / n, options.confidence, options.max_iterations);
  }
  result.iterations = it;
  result.inliers = best;
  result.found = best >= 4;
  if (!result.found) result.H.setZero();
  return result;
}

}  // namespace mspipe::slam
