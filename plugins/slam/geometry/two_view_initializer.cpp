#include "geometry/two_view_initializer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <future>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "geometry/bundle_adjustment.hpp"
#include "geometry/random_sampling.hpp"
#include "geometry/triangulation.hpp"
#include "geometry/two_view_dlt.hpp"

namespace mspipe::slam {

std::string TwoViewOptions::validate() const {
  std::ostringstream m;
  if (!(sigma_px > 0))
    m << "sigma_px = " << sigma_px << " must be > 0";
  else if (ransac_iterations < 1)
    m << "ransac_iterations = " << ransac_iterations << " must be >= 1";
  else if (!(homography_ratio > 0 && homography_ratio < 1))
    m << "homography_ratio = " << homography_ratio << " must be in (0, 1)";
  else if (!(min_parallax_deg >= 0 && min_parallax_deg < 90))
    m << "min_parallax_deg = " << min_parallax_deg << " must be in [0, 90)";
  else if (min_triangulated < 8)
    m << "min_triangulated = " << min_triangulated << " must be >= 8";
  return m.str();
}

namespace {

constexpr double kChi2OneDof = 3.841;  // 95 %: the epipolar distance is 1-dimensional
constexpr double kChi2TwoDof = 5.991;  // 95 %: transfer error; also F's score offset so H and F scores compare
// Rays closer than this (about 0.36 degrees) fix no depth: such points neither
// confirm nor refute a motion's cheirality, so they count as consistent with
// it but are not triangulated.
constexpr double kDepthlessParallaxCos = 0.99998;
constexpr double kMinGoodFraction = 0.9;  // of the model's inliers, reconstructed by the chosen motion
// A homography's wrong twin explains the matches exactly and fails only by
// putting points behind a camera. ORB-SLAM calls it ambiguous when it keeps
// 75 % of the best solution's points; with forward motion the twin keeps
// 75-90 % and that refused most planar scenes, while the right solution loses
// only the rare outlier that passed as an inlier. So: ambiguous when the
// runner-up keeps 90 % of the best (it then disagrees on fewer than 10 %).
constexpr double kHomographyAmbiguity = 0.9;
constexpr double kFundamentalAmbiguity = 0.7;  // another essential solution with 70 % of the best: ambiguous (ORB-SLAM)
constexpr double kReprojectionChi2 = 4.0;      // reprojection error bound in sigma^2 for reconstructed points

using Points = std::vector<Eigen::Vector2d>;
using MinimalSet = std::array<int, 8>;

/// Hartley's normalisation: centroid to the origin, mean distance sqrt(2).
struct Normalised {
  Points points;
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
};

Normalised normalise(const Points& p) {
  Normalised n;
  n.T = hartley_normalisation(p);
  n.points.reserve(p.size());
  for (const auto& x : p) n.points.push_back((n.T * x.homogeneous()).hnormalized());
  return n;
}

/// DLT homography b ~ H a over the listed correspondences (normalised points).
Eigen::Matrix3d solve_homography(const Points& a, const Points& b, const int* indices, std::size_t count) {
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    const double x = a[indices[k]].x(), y = a[indices[k]].y();
    const double u = b[indices[k]].x(), v = b[indices[k]].y();
    Eigen::Matrix<double, 9, 1> r1, r2;
    homography_dlt_rows(x, y, u, v, r1, r2);
    AtA.noalias() += r1 * r1.transpose() + r2 * r2.transpose();
  }
  return dlt_null_vector(AtA);
}

/// 8-point fundamental matrix b^T F a = 0 (normalised points), rank 2 enforced.
Eigen::Matrix3d solve_fundamental(const Points& a, const Points& b, const int* indices, std::size_t count) {
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    const double x = a[indices[k]].x(), y = a[indices[k]].y();
    const double u = b[indices[k]].x(), v = b[indices[k]].y();
    const Eigen::Matrix<double, 9, 1> r = fundamental_dlt_row(x, y, u, v);
    AtA.noalias() += r * r.transpose();
  }
  const Eigen::Matrix3d F = dlt_null_vector(AtA);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d s = svd.singularValues();
  s(2) = 0;
  return svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
}

struct Score {
  double score = 0;
  std::vector<char> inliers;
  int num_inliers = 0;
};

/// ORB-SLAM's score: for each direction, sum of (bound - chi2) over the
/// matches under the bound; an inlier passes both directions.
Score score_homography(const Eigen::Matrix3d& H21, const Points& x1, const Points& x2, double inv_sigma2) {
  const Eigen::Matrix3d H12 = H21.inverse();
  Score s;
  s.inliers.assign(x1.size(), 0);
  if (!H12.allFinite()) return s;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    bool inlier = true;
    const Eigen::Vector3d p2 = H21 * x1[i].homogeneous();
    const double e2 = (p2.hnormalized() - x2[i]).squaredNorm() * inv_sigma2;
    if (e2 <= kChi2TwoDof)  // also false for NaN (transfer to infinity)
      s.score += kChi2TwoDof - e2;
    else
      inlier = false;
    const Eigen::Vector3d p1 = H12 * x2[i].homogeneous();
    const double e1 = (p1.hnormalized() - x1[i]).squaredNorm() * inv_sigma2;
    if (e1 <= kChi2TwoDof)
      s.score += kChi2TwoDof - e1;
    else
      inlier = false;
    s.inliers[i] = inlier;
    s.num_inliers += inlier;
  }
  return s;
}

double squared_line_distance(const Eigen::Vector3d& line, const Eigen::Vector2d& x) {
  const double num = line.x() * x.x() + line.y() * x.y() + line.z();
  return num * num / (line.x() * line.x() + line.y() * line.y());
}

Score score_fundamental(const Eigen::Matrix3d& F21, const Points& x1, const Points& x2, double inv_sigma2) {
  Score s;
  s.inliers.assign(x1.size(), 0);
  for (std::size_t i = 0; i < x1.size(); ++i) {
    bool inlier = true;
    const double e2 = squared_line_distance(F21 * x1[i].homogeneous(), x2[i]) * inv_sigma2;
    if (e2 <= kChi2OneDof)
      s.score += kChi2TwoDof - e2;
    else
      inlier = false;
    const double e1 = squared_line_distance(F21.transpose() * x2[i].homogeneous(), x1[i]) * inv_sigma2;
    if (e1 <= kChi2OneDof)
      s.score += kChi2TwoDof - e1;
    else
      inlier = false;
    s.inliers[i] = inlier;
    s.num_inliers += inlier;
  }
  return s;
}

struct ModelFit {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();  ///< H21 or F21 in pixels
  Score score;
};

enum class ModelKind { kHomography, kFundamental };

/// RANSAC over the shared minimal sets, then a least-squares re-fit on the
/// inliers (kept while it raises the score): the minimal-set model carries the
/// noise of 8 points, the re-fit that of hundreds.
ModelFit fit_model(ModelKind kind, const Normalised& n1, const Normalised& n2, const std::vector<MinimalSet>& sets,
                   const Points& x1, const Points& x2, double inv_sigma2) {
  const Eigen::Matrix3d T2_inv = n2.T.inverse();
  const auto solve = [&](const int* indices, std::size_t count) -> Eigen::Matrix3d {
    if (kind == ModelKind::kHomography) return T2_inv * solve_homography(n1.points, n2.points, indices, count) * n1.T;
    return n2.T.transpose() * solve_fundamental(n1.points, n2.points, indices, count) * n1.T;
  };
  const auto score = [&](const Eigen::Matrix3d& M) {
    return kind == ModelKind::kHomography ? score_homography(M, x1, x2, inv_sigma2)
                                          : score_fundamental(M, x1, x2, inv_sigma2);
  };
  ModelFit best;
  for (const MinimalSet& set : sets) {
    const Eigen::Matrix3d M = solve(set.data(), set.size());
    if (!M.allFinite()) continue;
    Score s = score(M);
    if (s.score > best.score.score) best = {M, std::move(s)};
  }
  for (int round = 0; round < 3 && best.score.num_inliers >= 8; ++round) {
    std::vector<int> indices;
    for (std::size_t i = 0; i < best.score.inliers.size(); ++i)
      if (best.score.inliers[i]) indices.push_back(static_cast<int>(i));
    const Eigen::Matrix3d M = solve(indices.data(), indices.size());
    if (!M.allFinite()) break;
    Score s = score(M);
    if (!(s.score > best.score.score)) break;
    best = {M, std::move(s)};
  }
  return best;
}

struct Motion {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;  ///< unit norm
};

struct Reconstruction {
  int good = 0;          ///< inliers consistent with the motion (depth, reprojection)
  int triangulated = 0;  ///< good and with enough parallax to fix their depth
  double parallax_deg = 0;
  std::vector<Eigen::Vector3d> points;
  std::vector<bool> mask;
};

Reconstruction reconstruct(const Motion& motion, const Points& x1, const Points& x2, const std::vector<char>& inliers,
                           const Eigen::Matrix3d& K, double sigma2) {
  const Eigen::Isometry3d T1 = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T2 = Eigen::Isometry3d::Identity();
  T2.linear() = motion.R;
  T2.translation() = motion.t;
  const double bound = kReprojectionChi2 * sigma2;
  Reconstruction r;
  r.points.assign(x1.size(), Eigen::Vector3d::Zero());
  r.mask.assign(x1.size(), false);
  std::vector<double> cosines;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    if (!inliers[i]) continue;
    Eigen::Vector3d X;
    if (!triangulate_dlt(K, T1, T2, x1[i], x2[i], &X)) continue;
    const double cosine = parallax_cosine(T1, T2, X);
    const Eigen::Vector3d X2 = T2 * X;
    if ((X.z() <= 0 || X2.z() <= 0) && cosine < kDepthlessParallaxCos) continue;
    const double e1 = ((K * X).hnormalized() - x1[i]).squaredNorm();
    const double e2 = ((K * X2).hnormalized() - x2[i]).squaredNorm();
    if (!(e1 <= bound) || !(e2 <= bound)) continue;
    ++r.good;
    cosines.push_back(cosine);
    if (cosine < kDepthlessParallaxCos) {
      r.points[i] = X;
      r.mask[i] = true;
      ++r.triangulated;
    }
  }
  if (!cosines.empty()) {
    const auto mid = cosines.begin() + static_cast<std::ptrdiff_t>(cosines.size() / 2);
    std::nth_element(cosines.begin(), mid, cosines.end());
    r.parallax_deg = std::acos(std::clamp(*mid, -1.0, 1.0)) * 180.0 / EIGEN_PI;
  }
  return r;
}

/// The four (R, t) of an essential matrix E = [t]x R.
std::vector<Motion> essential_motions(const Eigen::Matrix3d& E) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  Eigen::Matrix3d R1 = svd.matrixU() * W * svd.matrixV().transpose();
  Eigen::Matrix3d R2 = svd.matrixU() * W.transpose() * svd.matrixV().transpose();
  if (R1.determinant() < 0) R1 = -R1;
  if (R2.determinant() < 0) R2 = -R2;
  const Eigen::Vector3d t = svd.matrixU().col(2).normalized();
  return {{R1, t}, {R1, -t}, {R2, t}, {R2, -t}};
}

/// Decompositions of a pixel homography (Malis and Vargas, via OpenCV), each
/// with the translation scaled to unit norm; our cheirality, reprojection and
/// parallax checks then choose among them.
std::vector<Motion> homography_motions(const Eigen::Matrix3d& H21, const Eigen::Matrix3d& K) {
  cv::Mat H_cv, K_cv;
  cv::eigen2cv(H21, H_cv);
  cv::eigen2cv(K, K_cv);
  std::vector<cv::Mat> rotations, translations, normals;
  cv::decomposeHomographyMat(H_cv, K_cv, rotations, translations, normals);
  std::vector<Motion> motions;
  for (std::size_t k = 0; k < rotations.size(); ++k) {
    Motion m;
    cv::cv2eigen(rotations[k], m.R);
    cv::cv2eigen(translations[k], m.t);
    const double norm = m.t.norm();
    if (!(norm > 1e-12) || !m.R.allFinite()) continue;  // pure rotation: no translation direction
    m.t /= norm;
    motions.push_back(m);
  }
  return motions;
}

/// Two-view bundle adjustment of the motion and the triangulated points
/// (camera 1 fixed at the origin). The scale is free, so the result is
/// brought back to a unit translation.
Motion refine_motion(const Motion& motion, const Reconstruction& r, const Points& x1, const Points& x2,
                     const Eigen::Matrix3d& K, double sigma2) {
  BundleAdjustment ba({K(0, 0), K(1, 1), K(0, 2), K(1, 2), 0.0});
  ba.add_camera(Eigen::Isometry3d::Identity(), true);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = motion.R;
  T.translation() = motion.t;
  ba.add_camera(T, false);
  for (std::size_t i = 0; i < x1.size(); ++i) {
    if (!r.mask[i]) continue;
    const int point = ba.add_point(r.points[i]);
    Observation o;
    o.point = point;
    o.inv_sigma2 = 1.0 / sigma2;
    o.camera = 0;
    o.pixel = x1[i];
    ba.add_observation(o);
    o.camera = 1;
    o.pixel = x2[i];
    ba.add_observation(o);
  }
  BundleAdjustmentOptions options;
  options.max_iterations = 15;
  const BundleAdjustmentReport report = ba.solve(options);
  const Eigen::Isometry3d refined = ba.camera(1);
  const double norm = refined.translation().norm();
  if (!report.usable || !(norm > 0) || !refined.matrix().allFinite()) return motion;
  return {refined.rotation(), refined.translation() / norm};
}

std::string format(double value) {
  std::ostringstream s;
  s.precision(3);
  s << value;
  return s.str();
}

}  // namespace

TwoViewResult initialize_two_view(const std::vector<cv::Point2f>& x1_in, const std::vector<cv::Point2f>& x2_in,
                                  const Eigen::Matrix3d& K, const TwoViewOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument("TwoViewOptions: " + problem);
  if (x1_in.size() != x2_in.size())
    throw std::invalid_argument("initialize_two_view: " + std::to_string(x1_in.size()) + " points in view 1 but " +
                                std::to_string(x2_in.size()) + " in view 2");
  if (!K.allFinite() || !(K(0, 0) > 0) || !(K(1, 1) > 0) || K.row(2) != Eigen::RowVector3d(0, 0, 1))
    throw std::invalid_argument("initialize_two_view: K is not a pinhole matrix (fx, fy > 0, last row 0 0 1)");
  const std::size_t n = x1_in.size();
  Points x1(n), x2(n);
  for (std::size_t i = 0; i < n; ++i) {
    x1[i] = Eigen::Vector2d(x1_in[i].x, x1_in[i].y);
    x2[i] = Eigen::Vector2d(x2_in[i].x, x2_in[i].y);
    if (!x1[i].allFinite() || !x2[i].allFinite())
      throw std::invalid_argument("initialize_two_view: match " + std::to_string(i) + " has a non-finite position");
  }

  TwoViewResult result;
  if (n < 8) {
    result.reason = std::to_string(n) + " matches, at least 8 needed";
    return result;
  }

  // The same minimal sets for both models, so neither is favoured by luck.
  MinimalSetSampler sampler(options.seed);
  std::vector<MinimalSet> sets(static_cast<std::size_t>(options.ransac_iterations));
  for (auto& set : sets) set = sampler.sample<8>(static_cast<int>(n));
  const Normalised n1 = normalise(x1), n2 = normalise(x2);
  const double inv_sigma2 = 1.0 / (options.sigma_px * options.sigma_px);
  auto homography = std::async(std::launch::async,
                               [&] { return fit_model(ModelKind::kHomography, n1, n2, sets, x1, x2, inv_sigma2); });
  const ModelFit fundamental = fit_model(ModelKind::kFundamental, n1, n2, sets, x1, x2, inv_sigma2);
  const ModelFit homography_fit = homography.get();

  result.score_h = homography_fit.score.score;
  result.score_f = fundamental.score.score;
  if (!(result.score_h + result.score_f > 0)) {
    result.reason = "neither a homography nor a fundamental matrix explains the matches";
    return result;
  }
  result.ratio = result.score_h / (result.score_h + result.score_f);
  const bool use_h = result.ratio > options.homography_ratio;
  result.model = use_h ? TwoViewResult::Model::kHomography : TwoViewResult::Model::kFundamental;
  const ModelFit& fit = use_h ? homography_fit : fundamental;
  const std::string model_name = use_h ? "homography" : "fundamental matrix";
  const int min_good =
      std::max(static_cast<int>(std::ceil(kMinGoodFraction * fit.score.num_inliers)), options.min_triangulated);
  if (fit.score.num_inliers < min_good || fit.score.num_inliers < 8) {
    result.reason = model_name + " has " + std::to_string(fit.score.num_inliers) + " inliers, " +
                    std::to_string(options.min_triangulated) + " needed (min_triangulated)";
    return result;
  }

  const std::vector<Motion> motions =
      use_h ? homography_motions(fit.M, K) : essential_motions(K.transpose() * fit.M * K);
  const double sigma2 = options.sigma_px * options.sigma_px;
  std::vector<Reconstruction> reconstructions;
  for (const Motion& m : motions) reconstructions.push_back(reconstruct(m, x1, x2, fit.score.inliers, K, sigma2));
  if (reconstructions.empty()) {
    result.reason = model_name + " has no translation (pure rotation): not enough parallax";
    return result;
  }
  std::size_t best = 0;
  for (std::size_t k = 1; k < reconstructions.size(); ++k)
    if (reconstructions[k].good > reconstructions[best].good) best = k;
  const Reconstruction& r = reconstructions[best];
  int rivals = 0, second_good = 0;
  for (std::size_t k = 0; k < reconstructions.size(); ++k) {
    if (k == best) continue;
    second_good = std::max(second_good, reconstructions[k].good);
    if (reconstructions[k].good > kFundamentalAmbiguity * r.good) ++rivals;
  }
  result.parallax_deg = r.parallax_deg;
  result.num_triangulated = r.triangulated;
  // Parallax first: with too little of it every candidate explains the
  // matches and "ambiguous" would hide the real cause.
  if (r.parallax_deg < options.min_parallax_deg) {
    result.reason = "median parallax " + format(r.parallax_deg) + " deg is below min_parallax_deg " +
                    format(options.min_parallax_deg) + " (" + model_name + ")";
    return result;
  }
  const bool ambiguous = use_h ? second_good >= kHomographyAmbiguity * r.good : rivals > 0;
  if (ambiguous) {
    result.reason = "ambiguous " + model_name + " motion: the best solution reconstructs " + std::to_string(r.good) +
                    " points, another " + std::to_string(second_good);
    return result;
  }
  if (r.good < min_good) {
    result.reason = "the " + model_name + " motion reconstructs " + std::to_string(r.good) + " of " +
                    std::to_string(fit.score.num_inliers) + " inliers, " + std::to_string(min_good) + " needed";
    return result;
  }
  if (r.triangulated < options.min_triangulated) {
    result.reason = std::to_string(r.triangulated) + " points triangulated with enough parallax, min_triangulated " +
                    std::to_string(options.min_triangulated);
    return result;
  }
  Motion motion = motions[best];
  Reconstruction final_r = r;
  if (options.refine) {
    // Re-triangulate under the refined motion with the same checks; keep it
    // unless it reconstructs clearly fewer points (a failed refinement).
    const Motion refined = refine_motion(motion, r, x1, x2, K, sigma2);
    Reconstruction refined_r = reconstruct(refined, x1, x2, fit.score.inliers, K, sigma2);
    if (refined_r.good >= r.good * 0.95 && refined_r.triangulated >= options.min_triangulated &&
        refined_r.parallax_deg >= options.min_parallax_deg) {
      motion = refined;
      final_r = std::move(refined_r);
    }
  }
  result.success = true;
  result.T_2_1.linear() = motion.R;
  result.T_2_1.translation() = motion.t;
  result.points = final_r.points;
  result.triangulated = final_r.mask;
  result.parallax_deg = final_r.parallax_deg;
  result.num_triangulated = final_r.triangulated;
  return result;
}

}  // namespace mspipe::slam
