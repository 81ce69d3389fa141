// RANSAC over putative correspondences (see correspondence_ransac.hpp).
#include "correspondence_ransac.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

#include <Eigen/SVD>

namespace mspipe::registration {
namespace {

// One-to-one inlier count of T over the matches taken in `order` (best
// feature distance first, so a point shared by several matches goes to its
// best one). `stamp` marks used points with the value `mark`. Stops as soon
// as `needed` can no longer be reached (returns a count below it).
struct Scorer {
  const std::vector<Eigen::Vector3f>& src;
  const std::vector<Eigen::Vector3f>& src_n;
  const std::vector<Eigen::Vector3f>& tgt;
  const std::vector<Eigen::Vector3f>& tgt_n;
  const std::vector<PointMatch>& matches;
  const std::vector<int>& order;
  float max_d2;
  float min_cos;  // -2: no normal test
  std::vector<int> src_stamp, tgt_stamp;
  int mark = 0;

  bool agrees(const Eigen::Matrix3f& R, const Eigen::Vector3f& t, const PointMatch& m) const {
    if ((R * src[m.source] + t - tgt[m.target]).squaredNorm() > max_d2) return false;
    return min_cos < -1.5f || (R * src_n[m.source]).dot(tgt_n[m.target]) >= min_cos;
  }

  int count(const Eigen::Isometry3f& T, int needed, std::vector<int>* inliers) {
    ++mark;
    const Eigen::Matrix3f R = T.linear();
    const Eigen::Vector3f t = T.translation();
    int n = 0;
    const int total = static_cast<int>(order.size());
    for (int k = 0; k < total; ++k) {
      if (n + (total - k) < needed) return n;
      const PointMatch& m = matches[order[k]];
      if (src_stamp[m.source] == mark || tgt_stamp[m.target] == mark || !agrees(R, t, m)) continue;
      src_stamp[m.source] = mark;
      tgt_stamp[m.target] = mark;
      ++n;
      if (inliers) inliers->push_back(order[k]);
    }
    return n;
  }
};

double rotation_angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

}  // namespace

std::string RansacOptions::validate() const {
  auto bad = [](const std::string& field, double value, const std::string& bound) {
    return field + " = " + std::to_string(value) + " must be " + bound;
  };
  if (!(inlier_distance > 0) || !std::isfinite(inlier_distance)) return bad("inlier_distance", inlier_distance, "> 0");
  if (max_iterations < 1) return bad("max_iterations", max_iterations, ">= 1");
  if (min_iterations < 0 || min_iterations > max_iterations)
    return bad("min_iterations", min_iterations, "in [0, max_iterations]");
  if (!(confidence > 0 && confidence < 1)) return bad("confidence", confidence, "in (0, 1)");
  if (!(edge_similarity >= 0 && edge_similarity <= 1)) return bad("edge_similarity", edge_similarity, "in [0, 1]");
  if (!(min_edge >= 0)) return bad("min_edge", min_edge, ">= 0");
  if (!(normal_max_angle_deg >= 0 && normal_max_angle_deg <= 180))
    return bad("normal_max_angle_deg", normal_max_angle_deg, "in [0, 180]");
  if (hypotheses < 1) return bad("hypotheses", hypotheses, ">= 1");
  if (refinements < 0) return bad("refinements", refinements, ">= 0");
  return {};
}

Eigen::Isometry3d fit_rigid(const std::vector<Eigen::Vector3f>& source, const std::vector<Eigen::Vector3f>& target,
                            const std::vector<PointMatch>& matches, const std::vector<int>& use) {
  if (use.size() < 3) return Eigen::Isometry3d::Identity();
  Eigen::Matrix3Xd s(3, use.size()), t(3, use.size());
  for (std::size_t k = 0; k < use.size(); ++k) {
    const PointMatch& m = matches[use[k]];
    s.col(k) = source[m.source].cast<double>();
    t.col(k) = target[m.target].cast<double>();
  }
  Eigen::Isometry3d T;
  T.matrix() = Eigen::umeyama(s, t, false);
  return T;
}

RansacResult ransac_rigid(const std::vector<Eigen::Vector3f>& source,
                          const std::vector<Eigen::Vector3f>& source_normals,
                          const std::vector<Eigen::Vector3f>& target,
                          const std::vector<Eigen::Vector3f>& target_normals, const std::vector<PointMatch>& matches,
                          const RansacOptions& o) {
  if (const auto problem = o.validate(); !problem.empty()) throw std::invalid_argument("RANSAC: " + problem);
  for (const PointMatch& m : matches)
    if (m.source < 0 || m.target < 0 || static_cast<std::size_t>(m.source) >= source.size() ||
        static_cast<std::size_t>(m.target) >= target.size())
      throw std::invalid_argument("RANSAC: match (" + std::to_string(m.source) + ", " + std::to_string(m.target) +
                                  ") out of range");
  const bool normals =
      o.normal_max_angle_deg > 0 && source_normals.size() == source.size() && target_normals.size() == target.size();
  RansacResult result;
  const int n = static_cast<int>(matches.size());
  if (n < 3) return result;

  std::vector<int> order(matches.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return matches[a].distance < matches[b].distance; });
  const float tau = static_cast<float>(o.inlier_distance);
  const float min_cos = normals ? static_cast<float>(std::cos(o.normal_max_angle_deg * M_PI / 180.0)) : -2.0f;
  Scorer scorer{source,
                source_normals,
                target,
                target_normals,
                matches,
                order,
                tau * tau,
                min_cos,
                std::vector<int>(source.size(), 0),
                std::vector<int>(target.size(), 0)};

  // Distinct hypotheses: a rotation apart by more than 10 degrees, or the
  // matched source points' centroid moved apart by more than 2 inlier distances.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const PointMatch& m : matches) centroid += source[m.source].cast<double>();
  centroid /= n;
  auto same = [&](const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    return rotation_angle_deg(a.linear(), b.linear()) < 10.0 && (a * centroid - b * centroid).norm() < 2 * tau;
  };
  std::vector<RigidHypothesis>& top = result.hypotheses;
  auto offer = [&](const Eigen::Isometry3d& T, int score) {
    for (auto& h : top)
      if (same(h.T_target_source, T)) {
        if (score > h.inliers) {
          h.T_target_source = T;
          h.inliers = score;
        }
        std::stable_sort(top.begin(), top.end(), [](const auto& a, const auto& b) { return a.inliers > b.inliers; });
        return;
      }
    if (static_cast<int>(top.size()) < o.hypotheses) {
      top.push_back({T, score, {}});
    } else if (score > top.back().inliers) {
      top.back() = {T, score, {}};
    } else {
      return;
    }
    std::stable_sort(top.begin(), top.end(), [](const auto& a, const auto& b) { return a.inliers > b.inliers; });
  };

  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  const double sim = o.edge_similarity;
  const float min_edge2 = static_cast<float>(o.min_edge * o.min_edge);
  const double log_fail = std::log(1.0 - o.confidence);
  int it = 0;
  for (; it < o.max_iterations; ++it) {
    if (it >= o.min_iterations && !top.empty()) {
      const double w = static_cast<double>(top.front().inliers) / n;
      const double p3 = w * w * w;
      if (p3 >= 1.0 || (p3 > 0 && it >= log_fail / std::log(1.0 - p3))) break;
    }
    const PointMatch* s[3] = {&matches[pick(rng)], &matches[pick(rng)], &matches[pick(rng)]};
    bool ok = true;
    for (int a = 0; a < 3 && ok; ++a)
      for (int b = a + 1; b < 3 && ok; ++b) {
        if (s[a]->source == s[b]->source || s[a]->target == s[b]->target) {
          ok = false;
          break;
        }
        const float ds = (source[s[a]->source] - source[s[b]->source]).squaredNorm();
        const float dt = (target[s[a]->target] - target[s[b]->target]).squaredNorm();
        if (ds < min_edge2 || dt < min_edge2) ok = false;
        if (sim > 0 && ok) {
          const double ls = std::sqrt(ds), lt = std::sqrt(dt);
          if (std::min(ls, lt) < sim * std::max(ls, lt)) ok = false;
        }
      }
    if (!ok) continue;
    // Collinear samples leave the rotation about their line undetermined.
    const Eigen::Vector3f e1 = source[s[1]->source] - source[s[0]->source];
    const Eigen::Vector3f e2 = source[s[2]->source] - source[s[0]->source];
    if (e1.cross(e2).norm() < 0.1f * e1.norm() * e2.norm()) continue;
    Eigen::Matrix3f S, D;
    for (int a = 0; a < 3; ++a) {
      S.col(a) = source[s[a]->source];
      D.col(a) = target[s[a]->target];
    }
    Eigen::Isometry3f T;
    T.matrix() = Eigen::umeyama(S, D, false);
    bool agree = true;
    for (int a = 0; a < 3 && agree; ++a) agree = scorer.agrees(T.linear(), T.translation(), *s[a]);
    if (!agree) continue;
    ++result.scored;
    const int needed = static_cast<int>(top.size()) < o.hypotheses ? 3 : top.back().inliers + 1;
    const int score = scorer.count(T, needed, nullptr);
    if (score >= needed) offer(T.cast<double>(), score);
  }
  result.iterations = it;

  // Refine each hypothesis on its inliers, then order and de-duplicate again.
  for (auto& h : top) {
    Eigen::Isometry3d T = h.T_target_source;
    for (int r = 0; r < o.refinements; ++r) {
      std::vector<int> inliers;
      scorer.count(T.cast<float>(), 0, &inliers);
      if (inliers.size() < 3) break;
      T = fit_rigid(source, target, matches, inliers);
    }
    h.T_target_source = T;
    h.inlier_matches.clear();
    h.inliers = scorer.count(T.cast<float>(), 0, &h.inlier_matches);
  }
  std::stable_sort(top.begin(), top.end(), [](const auto& a, const auto& b) { return a.inliers > b.inliers; });
  std::vector<RigidHypothesis> distinct;
  for (auto& h : top) {
    const bool dup = std::any_of(distinct.begin(), distinct.end(),
                                 [&](const RigidHypothesis& d) { return same(d.T_target_source, h.T_target_source); });
    if (!dup && h.inliers >= 3) distinct.push_back(std::move(h));
  }
  top = std::move(distinct);
  return result;
}

}  // namespace mspipe::registration
