#include "tracking/orb_matcher.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "features/hamming.hpp"

namespace mspipe::slam {

namespace {

// The best and second-best descriptor distances of a search, for the ratio test.
struct BestTwo {
  int best = std::numeric_limits<int>::max(), second = std::numeric_limits<int>::max(), index = -1;
  void offer(int d, int i) {
    if (d < best) {
      second = best;
      best = d;
      index = i;
    } else if (d < second) {
      second = d;
    }
  }
  /// A candidate within `max_distance`, distinctly better than the second (best < ratio x second).
  bool passes(int max_distance, double ratio) const {
    return index >= 0 && best <= max_distance && best < ratio * second;
  }
};

constexpr int kHistogramLength = 30;

int rotation_bin(float angle1, float angle2) {
  float rot = angle1 - angle2;
  if (rot < 0.0f) rot += 360.0f;
  int bin = static_cast<int>(std::lround(rot * kHistogramLength / 360.0f));
  if (bin >= kHistogramLength) bin -= kHistogramLength;
  return std::clamp(bin, 0, kHistogramLength - 1);
}

// Indexes stored in bins other than the three dominant ones.
std::vector<int> orientation_outliers(const std::vector<std::vector<int>>& histogram) {
  int i1 = -1, i2 = -1, i3 = -1;
  three_largest_bins(histogram, &i1, &i2, &i3);
  std::vector<int> out;
  for (int b = 0; b < kHistogramLength; ++b) {
    if (b == i1 || b == i2 || b == i3) continue;
    out.insert(out.end(), histogram[static_cast<std::size_t>(b)].begin(), histogram[static_cast<std::size_t>(b)].end());
  }
  return out;
}

// Clears the matches orientation_outliers() names; returns how many were set.
int clear_orientation_outliers(const std::vector<std::vector<int>>& histogram, std::vector<MapPointPtr>& matches) {
  int cleared = 0;
  for (int idx : orientation_outliers(histogram)) {
    MapPointPtr& m = matches[static_cast<std::size_t>(idx)];
    if (m) ++cleared;
    m = nullptr;
  }
  return cleared;
}

bool is_rejected(const FeatureSet& f, int i) {
  return !f.rejected.empty() && f.rejected[static_cast<std::size_t>(i)] != 0;
}

double radius_by_viewing_cos(float view_cos) { return view_cos > 0.998f ? 2.5 : 4.0; }

bool epipolar_distance_ok(const cv::KeyPoint& k1, const cv::KeyPoint& k2, const Eigen::Matrix3d& F12,
                          const ScalePyramid& pyramid) {
  // Line in image 2: l = F12 x1.
  const double a = F12(0, 0) * k1.pt.x + F12(0, 1) * k1.pt.y + F12(0, 2);
  const double b = F12(1, 0) * k1.pt.x + F12(1, 1) * k1.pt.y + F12(1, 2);
  const double c = F12(2, 0) * k1.pt.x + F12(2, 1) * k1.pt.y + F12(2, 2);
  const double num = a * k2.pt.x + b * k2.pt.y + c;
  const double den = a * a + b * b;
  if (den == 0.0) return false;
  return num * num / den < 3.84 * pyramid.sigma2[static_cast<std::size_t>(k2.octave)];
}

// Calls on_node(indexes_a, indexes_b) for each vocabulary node that the two
// feature vectors share, in node order: the walk every BoW-guided search
// makes over two sorted maps, skipping ahead with lower_bound.
template <typename FeatureVectorT, typename OnNode>
void for_each_shared_node(const FeatureVectorT& a, const FeatureVectorT& b, OnNode&& on_node) {
  auto ia = a.begin();
  auto ib = b.begin();
  while (ia != a.end() && ib != b.end()) {
    if (ia->first < ib->first) {
      ia = a.lower_bound(ib->first);
      continue;
    }
    if (ib->first < ia->first) {
      ib = b.lower_bound(ia->first);
      continue;
    }
    on_node(ia->second, ib->second);
    ++ia;
    ++ib;
  }
}

}  // namespace

void three_largest_bins(const std::vector<std::vector<int>>& histogram, int* i1, int* i2, int* i3) {
  std::size_t m1 = 0, m2 = 0, m3 = 0;
  *i1 = *i2 = *i3 = -1;
  for (int b = 0; b < static_cast<int>(histogram.size()); ++b) {
    const std::size_t s = histogram[static_cast<std::size_t>(b)].size();
    if (s > m1) {
      m3 = m2;
      *i3 = *i2;
      m2 = m1;
      *i2 = *i1;
      m1 = s;
      *i1 = b;
    } else if (s > m2) {
      m3 = m2;
      *i3 = *i2;
      m2 = s;
      *i2 = b;
    } else if (s > m3) {
      m3 = s;
      *i3 = b;
    }
  }
  if (static_cast<double>(m2) < 0.1 * static_cast<double>(m1)) {
    *i2 = -1;
    *i3 = -1;
  } else if (static_cast<double>(m3) < 0.1 * static_cast<double>(m1)) {
    *i3 = -1;
  }
}

Eigen::Matrix3d fundamental_between(const Eigen::Isometry3d& T_c1_w, const Eigen::Isometry3d& T_c2_w,
                                    const Eigen::Matrix3d& K) {
  const Eigen::Isometry3d T_21 = T_c2_w * T_c1_w.inverse();
  const Eigen::Vector3d t = T_21.translation();
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d E = tx * T_21.linear();
  const Eigen::Matrix3d K_inv = K.inverse();
  return K_inv.transpose() * E * K_inv;
}

bool project_into_frame(const SlamFrame& frame, const MapPoint& point, float view_cos_limit, ProjectedPoint* out) {
  const Eigen::Vector3d P = point.position_at(frame.timestamp);
  const Eigen::Vector3d Pc = frame.T_cw() * P;
  if (Pc.z() <= 0) return false;
  const SlamCamera& cam = *frame.camera;
  const double inv_z = 1.0 / Pc.z();
  const double u = cam.fx * Pc.x() * inv_z + cam.cx;
  const double v = cam.fy * Pc.y() * inv_z + cam.cy;
  if (!cam.in_image(u, v)) return false;
  const Eigen::Vector3d PO = P - frame.center();
  const double distance = PO.norm();
  if (distance < 0.8 * point.min_distance || distance > 1.2 * point.max_distance) return false;
  const double view_cos = PO.dot(point.normal) / distance;
  if (view_cos < view_cos_limit) return false;
  if (out) {
    out->u = static_cast<float>(u);
    out->v = static_cast<float>(v);
    out->right_u = cam.bf > 0 ? static_cast<float>(u - cam.bf * inv_z) : std::numeric_limits<float>::quiet_NaN();
    out->level = point.predict_level(distance, *frame.pyramid);
    out->view_cos = static_cast<float>(view_cos);
  }
  return true;
}

OrbMatcher::OrbMatcher(double nn_ratio, bool check_orientation)
    : nn_ratio_(nn_ratio), check_orientation_(check_orientation) {}

int OrbMatcher::search_by_projection(SlamFrame& frame, const std::vector<ProjectedPoint>& projected, double th) const {
  const FeatureSet& f = frame.features;
  const ScalePyramid& pyr = *frame.pyramid;
  int matches = 0;
  for (const ProjectedPoint& pp : projected) {
    const MapPoint& p = *pp.point;
    if (p.bad()) continue;
    const double r = th * radius_by_viewing_cos(pp.view_cos) * pyr.scale[static_cast<std::size_t>(pp.level)];
    const std::vector<int> candidates = f.in_area(pp.u, pp.v, static_cast<float>(r), pp.level - 1, pp.level);
    if (candidates.empty()) continue;
    int best = std::numeric_limits<int>::max(), best2 = best, best_level = -1, best_level2 = -1, best_idx = -1;
    for (int idx : candidates) {
      const auto k = static_cast<std::size_t>(idx);
      if (frame.points[k] && !frame.points[k]->bad()) continue;  // taken (this search or earlier)
      if (!std::isnan(pp.right_u) && f.has_right(k) && std::fabs(pp.right_u - f.right_u[k]) > r) continue;
      const int d = descriptor_distance(p.descriptor, f.descriptors.row(idx));
      if (d < best) {
        best2 = best;
        best_level2 = best_level;
        best = d;
        best_level = f.keys_un[k].octave;
        best_idx = idx;
      } else if (d < best2) {
        best_level2 = f.keys_un[k].octave;
        best2 = d;
      }
    }
    if (best > kOrbThHigh) continue;
    if (best_level == best_level2 && best > nn_ratio_ * best2) continue;
    frame.points[static_cast<std::size_t>(best_idx)] = pp.point;
    ++matches;
  }
  return matches;
}

int OrbMatcher::search_by_projection(SlamFrame& current, const SlamFrame& last, double th, bool monocular) const {
  const FeatureSet& f = current.features;
  const SlamCamera& cam = *current.camera;
  const ScalePyramid& pyr = *current.pyramid;
  std::vector<std::vector<int>> histogram(kHistogramLength);
  // Camera motion along the optical axis decides which pyramid levels can match.
  const Eigen::Vector3d t_lc = last.T_cw() * current.center();
  const bool forward = !monocular && t_lc.z() > cam.baseline;
  const bool backward = !monocular && -t_lc.z() > cam.baseline;
  int matches = 0;
  for (std::size_t i = 0; i < last.points.size(); ++i) {
    const MapPointPtr& p = last.points[i];
    if (!p || last.outliers[i] || p->bad()) continue;
    const Eigen::Vector3d Pc = current.T_cw() * p->position_at(current.timestamp);
    if (Pc.z() <= 0) continue;
    const double inv_z = 1.0 / Pc.z();
    const double u = cam.fx * Pc.x() * inv_z + cam.cx, v = cam.fy * Pc.y() * inv_z + cam.cy;
    if (!cam.in_image(u, v)) continue;
    const int last_octave = last.features.keys_un[i].octave;
    const double radius = th * pyr.scale[static_cast<std::size_t>(last_octave)];
    std::vector<int> candidates;
    const auto fu = static_cast<float>(u), fv = static_cast<float>(v), fr = static_cast<float>(radius);
    if (forward)
      candidates = f.in_area(fu, fv, fr, last_octave);
    else if (backward)
      candidates = f.in_area(fu, fv, fr, 0, last_octave);
    else
      candidates = f.in_area(fu, fv, fr, last_octave - 1, last_octave + 1);
    if (candidates.empty()) continue;
    const bool has_ur = cam.bf > 0;
    const double ur = has_ur ? u - cam.bf * inv_z : 0.0;
    int best = std::numeric_limits<int>::max(), best_idx = -1;
    for (int idx : candidates) {
      const auto k = static_cast<std::size_t>(idx);
      if (current.points[k] && !current.points[k]->bad()) continue;
      if (has_ur && f.has_right(k) && std::fabs(ur - f.right_u[k]) > radius) continue;
      const int d = descriptor_distance(p->descriptor, f.descriptors.row(idx));
      if (d < best) {
        best = d;
        best_idx = idx;
      }
    }
    if (best > kOrbThHigh) continue;
    current.points[static_cast<std::size_t>(best_idx)] = p;
    ++matches;
    if (check_orientation_)
      histogram[static_cast<std::size_t>(
                    rotation_bin(last.features.keys_un[i].angle, f.keys_un[static_cast<std::size_t>(best_idx)].angle))]
          .push_back(best_idx);
  }
  if (check_orientation_) matches -= clear_orientation_outliers(histogram, current.points);
  return matches;
}

int OrbMatcher::search_by_projection(SlamFrame& frame, const KeyFrame& keyframe,
                                     const std::set<std::uint64_t>& already_found, double th, int max_distance) const {
  const FeatureSet& f = frame.features;
  const SlamCamera& cam = *frame.camera;
  const ScalePyramid& pyr = *frame.pyramid;
  std::vector<std::vector<int>> histogram(kHistogramLength);
  int matches = 0;
  for (std::size_t i = 0; i < keyframe.points.size(); ++i) {
    const MapPointPtr& p = keyframe.points[i];
    if (!p || p->bad() || already_found.count(p->id) > 0) continue;
    const Eigen::Vector3d P = p->position_at(frame.timestamp);
    const Eigen::Vector3d Pc = frame.T_cw() * P;
    if (Pc.z() <= 0) continue;
    const double u = cam.fx * Pc.x() / Pc.z() + cam.cx, v = cam.fy * Pc.y() / Pc.z() + cam.cy;
    if (!cam.in_image(u, v)) continue;
    const double distance = (P - frame.center()).norm();
    if (distance < 0.8 * p->min_distance || distance > 1.2 * p->max_distance) continue;
    const int level = p->predict_level(distance, pyr);
    const double radius = th * pyr.scale[static_cast<std::size_t>(level)];
    const std::vector<int> candidates =
        f.in_area(static_cast<float>(u), static_cast<float>(v), static_cast<float>(radius), level - 1, level + 1);
    int best = std::numeric_limits<int>::max(), best_idx = -1;
    for (int idx : candidates) {
      if (frame.points[static_cast<std::size_t>(idx)]) continue;
      const int d = descriptor_distance(p->descriptor, f.descriptors.row(idx));
      if (d < best) {
        best = d;
        best_idx = idx;
      }
    }
    if (best > max_distance) continue;
    frame.points[static_cast<std::size_t>(best_idx)] = p;
    ++matches;
    if (check_orientation_)
      histogram[static_cast<std::size_t>(rotation_bin(keyframe.features.keys_un[i].angle,
                                                      f.keys_un[static_cast<std::size_t>(best_idx)].angle))]
          .push_back(best_idx);
  }
  if (check_orientation_) matches -= clear_orientation_outliers(histogram, frame.points);
  return matches;
}

int OrbMatcher::search_for_initialization(const SlamFrame& f1, const SlamFrame& f2,
                                          std::vector<cv::Point2f>& prev_matched, std::vector<int>& matches12,
                                          int window, int max_octave) const {
  const FeatureSet& a = f1.features;
  const FeatureSet& b = f2.features;
  matches12.assign(a.size(), -1);
  std::vector<int> matched_distance(b.size(), std::numeric_limits<int>::max());
  std::vector<int> matches21(b.size(), -1);
  std::vector<std::vector<int>> histogram(kHistogramLength);
  int n = 0;
  for (std::size_t i1 = 0; i1 < a.size(); ++i1) {
    const cv::KeyPoint& k1 = a.keys_un[i1];
    if (k1.octave > max_octave || is_rejected(a, static_cast<int>(i1))) continue;
    const std::vector<int> candidates =
        b.in_area(prev_matched[i1].x, prev_matched[i1].y, static_cast<float>(window), k1.octave, k1.octave);
    if (candidates.empty()) continue;
    const cv::Mat d1 = a.descriptors.row(static_cast<int>(i1));
    BestTwo bt;
    for (int i2 : candidates) {
      const int d = descriptor_distance(d1, b.descriptors.row(i2));
      if (matched_distance[static_cast<std::size_t>(i2)] <= d) continue;
      bt.offer(d, i2);
    }
    if (!bt.passes(kOrbThLow, nn_ratio_)) continue;
    const int best = bt.best, best_idx = bt.index;
    const auto j = static_cast<std::size_t>(best_idx);
    if (matches21[j] >= 0) {
      matches12[static_cast<std::size_t>(matches21[j])] = -1;
      --n;
    }
    matches12[i1] = best_idx;
    matches21[j] = static_cast<int>(i1);
    matched_distance[j] = best;
    ++n;
    if (check_orientation_)
      histogram[static_cast<std::size_t>(rotation_bin(k1.angle, b.keys_un[j].angle))].push_back(static_cast<int>(i1));
  }
  if (check_orientation_) {
    for (int i1 : orientation_outliers(histogram)) {
      auto& m = matches12[static_cast<std::size_t>(i1)];
      if (m >= 0) {
        m = -1;
        --n;
      }
    }
  }
  for (std::size_t i1 = 0; i1 < matches12.size(); ++i1)
    if (matches12[i1] >= 0) prev_matched[i1] = b.keys_un[static_cast<std::size_t>(matches12[i1])].pt;
  return n;
}

int OrbMatcher::search_by_bow(const KeyFrame& keyframe, const SlamFrame& frame,
                              std::vector<MapPointPtr>& matches) const {
  const FeatureSet& fk = keyframe.features;
  const FeatureSet& ff = frame.features;
  matches.assign(ff.size(), nullptr);
  std::vector<std::vector<int>> histogram(kHistogramLength);
  int n = 0;
  for_each_shared_node(fk.feature_vector, ff.feature_vector, [&](const auto& indexes_a, const auto& indexes_b) {
    for (int ik : indexes_a) {
      const MapPointPtr& p = keyframe.points[static_cast<std::size_t>(ik)];
      if (!p || p->bad() || is_rejected(fk, ik)) continue;
      const cv::Mat dk = fk.descriptors.row(ik);
      BestTwo bt;
      for (int i_f : indexes_b) {
        if (matches[static_cast<std::size_t>(i_f)] || is_rejected(ff, i_f)) continue;
        const int d = descriptor_distance(dk, ff.descriptors.row(i_f));
        bt.offer(d, i_f);
      }
      if (!bt.passes(kOrbThLow, nn_ratio_)) continue;
      const int best_idx = bt.index;
      matches[static_cast<std::size_t>(best_idx)] = p;
      ++n;
      if (check_orientation_)
        histogram[static_cast<std::size_t>(rotation_bin(fk.keys_un[static_cast<std::size_t>(ik)].angle,
                                                        ff.keys_un[static_cast<std::size_t>(best_idx)].angle))]
            .push_back(best_idx);
    }
  });
  if (check_orientation_) n -= clear_orientation_outliers(histogram, matches);
  return n;
}

int OrbMatcher::search_exhaustive(const KeyFrame& keyframe, const SlamFrame& frame,
                                  std::vector<MapPointPtr>& matches) const {
  const FeatureSet& fk = keyframe.features;
  const FeatureSet& ff = frame.features;
  if (matches.empty()) matches.assign(ff.size(), nullptr);
  std::set<std::uint64_t> taken;
  for (const MapPointPtr& p : matches)
    if (p) taken.insert(p->id);
  // Claims of this call: frame feature -> (distance, keyframe feature).
  std::vector<std::pair<int, int>> claim(ff.size(), {std::numeric_limits<int>::max(), -1});
  for (std::size_t ik = 0; ik < keyframe.points.size(); ++ik) {
    const MapPointPtr& p = keyframe.points[ik];
    if (!p || p->bad() || taken.count(p->id) > 0 || is_rejected(fk, static_cast<int>(ik))) continue;
    const std::uint8_t* dk = fk.descriptors.ptr<std::uint8_t>(static_cast<int>(ik));
    BestTwo bt;
    for (std::size_t i_f = 0; i_f < ff.size(); ++i_f) {
      if (matches[i_f] || is_rejected(ff, static_cast<int>(i_f))) continue;
      const int d = hamming_256(dk, ff.descriptors.ptr<std::uint8_t>(static_cast<int>(i_f)));
      bt.offer(d, static_cast<int>(i_f));
    }
    if (!bt.passes(kOrbThLow, nn_ratio_)) continue;
    const int best = bt.best, best_idx = bt.index;
    auto& c = claim[static_cast<std::size_t>(best_idx)];
    if (best < c.first) c = {best, static_cast<int>(ik)};
  }
  std::vector<std::vector<int>> histogram(kHistogramLength);
  int n = 0;
  for (std::size_t i_f = 0; i_f < ff.size(); ++i_f) {
    const int ik = claim[i_f].second;
    if (ik < 0) continue;
    matches[i_f] = keyframe.points[static_cast<std::size_t>(ik)];
    ++n;
    if (check_orientation_)
      histogram[static_cast<std::size_t>(
                    rotation_bin(fk.keys_un[static_cast<std::size_t>(ik)].angle, ff.keys_un[i_f].angle))]
          .push_back(static_cast<int>(i_f));
  }
  if (check_orientation_) n -= clear_orientation_outliers(histogram, matches);
  return n;
}

int OrbMatcher::search_by_bow(const KeyFrame& kf1, const KeyFrame& kf2, std::vector<MapPointPtr>& matches12) const {
  const FeatureSet& f1 = kf1.features;
  const FeatureSet& f2 = kf2.features;
  matches12.assign(f1.size(), nullptr);
  std::vector<bool> matched2(f2.size(), false);
  std::vector<std::vector<int>> histogram(kHistogramLength);
  int n = 0;
  for_each_shared_node(f1.feature_vector, f2.feature_vector, [&](const auto& indexes_a, const auto& indexes_b) {
    for (int i1 : indexes_a) {
      const MapPointPtr& p1 = kf1.points[static_cast<std::size_t>(i1)];
      if (!p1 || p1->bad()) continue;
      const cv::Mat d1 = f1.descriptors.row(i1);
      BestTwo bt;
      for (int i2 : indexes_b) {
        const MapPointPtr& p2 = kf2.points[static_cast<std::size_t>(i2)];
        if (matched2[static_cast<std::size_t>(i2)] || !p2 || p2->bad()) continue;
        const int d = descriptor_distance(d1, f2.descriptors.row(i2));
        bt.offer(d, i2);
      }
      if (!bt.passes(kOrbThLow, nn_ratio_)) continue;
      const int best_idx = bt.index;
      matches12[static_cast<std::size_t>(i1)] = kf2.points[static_cast<std::size_t>(best_idx)];
      matched2[static_cast<std::size_t>(best_idx)] = true;
      ++n;
      if (check_orientation_)
        histogram[static_cast<std::size_t>(rotation_bin(f1.keys_un[static_cast<std::size_t>(i1)].angle,
                                                        f2.keys_un[static_cast<std::size_t>(best_idx)].angle))]
            .push_back(i1);
    }
  });
  if (check_orientation_) n -= clear_orientation_outliers(histogram, matches12);
  return n;
}

int OrbMatcher::search_for_triangulation(const KeyFrame& kf1, const KeyFrame& kf2, const Eigen::Matrix3d& F12,
                                         std::vector<std::pair<int, int>>& matches, bool only_stereo) const {
  const FeatureSet& f1 = kf1.features;
  const FeatureSet& f2 = kf2.features;
  const SlamCamera& cam = *kf2.camera;
  const ScalePyramid& pyr = *kf2.pyramid;
  // Epipole of camera 1 in image 2.
  const Eigen::Vector3d C2 = kf2.T_cw() * kf1.center();
  const double ex = cam.fx * C2.x() / C2.z() + cam.cx, ey = cam.fy * C2.y() / C2.z() + cam.cy;

  std::vector<bool> matched2(f2.size(), false);
  std::vector<int> matches12(f1.size(), -1);
  std::vector<std::vector<int>> histogram(kHistogramLength);
  for_each_shared_node(f1.feature_vector, f2.feature_vector, [&](const auto& indexes_a, const auto& indexes_b) {
    for (int i1 : indexes_a) {
      const auto k1 = static_cast<std::size_t>(i1);
      if (kf1.points[k1] || is_rejected(f1, i1)) continue;
      const bool stereo1 = f1.has_right(k1);
      if (only_stereo && !stereo1) continue;
      const cv::KeyPoint& kp1 = f1.keys_un[k1];
      const cv::Mat d1 = f1.descriptors.row(i1);
      int best = kOrbThLow, best_idx = -1;
      for (int i2 : indexes_b) {
        const auto k2 = static_cast<std::size_t>(i2);
        if (kf2.points[k2] || matched2[k2] || is_rejected(f2, i2)) continue;
        const bool stereo2 = f2.has_right(k2);
        if (only_stereo && !stereo2) continue;
        const int d = descriptor_distance(d1, f2.descriptors.row(i2));
        if (d > kOrbThLow || d > best) continue;
        const cv::KeyPoint& kp2 = f2.keys_un[k2];
        if (!stereo1 && !stereo2) {
          const double dx = ex - kp2.pt.x, dy = ey - kp2.pt.y;
          if (dx * dx + dy * dy < 100.0 * pyr.scale[static_cast<std::size_t>(kp2.octave)]) continue;
        }
        if (epipolar_distance_ok(kp1, kp2, F12, pyr)) {
          best_idx = i2;
          best = d;
        }
      }
      if (best_idx < 0) continue;
      matched2[static_cast<std::size_t>(best_idx)] = true;
      matches12[k1] = best_idx;
      if (check_orientation_)
        histogram[static_cast<std::size_t>(
                      rotation_bin(kp1.angle, f2.keys_un[static_cast<std::size_t>(best_idx)].angle))]
            .push_back(i1);
    }
  });
  if (check_orientation_)
    for (int i1 : orientation_outliers(histogram)) matches12[static_cast<std::size_t>(i1)] = -1;
  matches.clear();
  for (std::size_t i = 0; i < matches12.size(); ++i)
    if (matches12[i] >= 0) matches.emplace_back(static_cast<int>(i), matches12[i]);
  return static_cast<int>(matches.size());
}

int OrbMatcher::fuse(const KeyFramePtr& keyframe, const std::vector<MapPointPtr>& points, Map& map, double th) const {
  const KeyFrame& kf = *keyframe;
  const FeatureSet& f = kf.features;
  const SlamCamera& cam = *kf.camera;
  const ScalePyramid& pyr = *kf.pyramid;
  int fused = 0;
  for (const MapPointPtr& p : points) {
    if (!p || p->bad() || p->observed_by(kf.id)) continue;
    const Eigen::Vector3d P = p->position_at(kf.timestamp);
    const Eigen::Vector3d Pc = kf.T_cw() * P;
    if (Pc.z() <= 0) continue;
    const double inv_z = 1.0 / Pc.z();
    const double u = cam.fx * Pc.x() * inv_z + cam.cx, v = cam.fy * Pc.y() * inv_z + cam.cy;
    if (!cam.in_image(u, v)) continue;
    const double ur = u - cam.bf * inv_z;
    const Eigen::Vector3d PO = P - kf.center();
    const double distance = PO.norm();
    if (distance < 0.8 * p->min_distance || distance > 1.2 * p->max_distance) continue;
    if (PO.dot(p->normal) < 0.5 * distance) continue;
    const int level = p->predict_level(distance, pyr);
    const double radius = th * pyr.scale[static_cast<std::size_t>(level)];
    const std::vector<int> candidates =
        f.in_area(static_cast<float>(u), static_cast<float>(v), static_cast<float>(radius));
    int best = std::numeric_limits<int>::max(), best_idx = -1;
    for (int idx : candidates) {
      const auto k = static_cast<std::size_t>(idx);
      const cv::KeyPoint& kp = f.keys_un[k];
      if (kp.octave < level - 1 || kp.octave > level) continue;
      const double ex = u - kp.pt.x, ey = v - kp.pt.y;
      const float inv_sigma2 = pyr.inv_sigma2[static_cast<std::size_t>(kp.octave)];
      if (f.has_right(k)) {
        const double er = ur - f.right_u[k];
        if ((ex * ex + ey * ey + er * er) * inv_sigma2 > 7.8) continue;
      } else if ((ex * ex + ey * ey) * inv_sigma2 > 5.99) {
        continue;
      }
      const int d = descriptor_distance(p->descriptor, f.descriptors.row(idx));
      if (d < best) {
        best = d;
        best_idx = idx;
      }
    }
    if (best > kOrbThLow) continue;
    const MapPointPtr existing = keyframe->points[static_cast<std::size_t>(best_idx)];
    if (existing && !existing->bad()) {
      if (existing->num_observations() > p->num_observations())
        map.replace_point(p, existing);
      else
        map.replace_point(existing, p);
    } else {
      map.add_observation(p, keyframe, best_idx);
    }
    ++fused;
  }
  return fused;
}

}  // namespace mspipe::slam
