#include "place_recognition/sim3_matching.hpp"

#include <limits>
#include <set>

#include "tracking/orb_matcher.hpp"

namespace mspipe::slam {

namespace {

struct Projection {
  double u = 0, v = 0;
  int level = 0;
  double radius = 0;
};

// Where a point at X_c (in a camera frame) appears in `kf`, and its search
// radius; false when behind, outside the image or out of its scale range.
bool project(const KeyFrame& kf, const MapPoint& p, const Eigen::Vector3d& X_c, double distance, double radius_px,
             Projection* out) {
  if (X_c.z() <= 0) return false;
  const SlamCamera& cam = *kf.camera;
  const double inv_z = 1.0 / X_c.z();
  out->u = cam.fx * X_c.x() * inv_z + cam.cx;
  out->v = cam.fy * X_c.y() * inv_z + cam.cy;
  if (!cam.in_image(out->u, out->v)) return false;
  if (distance < 0.8 * p.min_distance || distance > 1.2 * p.max_distance) return false;
  out->level = p.predict_level(distance, *kf.pyramid);
  out->radius = radius_px * kf.pyramid->scale[static_cast<std::size_t>(out->level)];
  return true;
}

// The best feature of `kf` for descriptor `d` in the projection's window at
// levels [level - 1, level]; `skip(idx)` excludes features. -1 when none.
template <typename Skip>
int best_feature(const KeyFrame& kf, const cv::Mat& d, const Projection& pr, int max_distance, Skip skip) {
  const FeatureSet& f = kf.features;
  int best = std::numeric_limits<int>::max(), best_idx = -1;
  for (int idx : f.in_area(static_cast<float>(pr.u), static_cast<float>(pr.v), static_cast<float>(pr.radius))) {
    const int level = f.keys_un[static_cast<std::size_t>(idx)].octave;
    if (level < pr.level - 1 || level > pr.level || skip(idx)) continue;
    const int dist = descriptor_distance(d, f.descriptors.row(idx));
    if (dist < best) {
      best = dist;
      best_idx = idx;
    }
  }
  return best <= max_distance ? best_idx : -1;
}

// Projection of a world point into a keyframe under S_c_w, with the checks of
// the loop searches (viewing angle under 60 degrees).
bool project_world(const KeyFrame& kf, const MapPoint& p, const Sim3& S_c_w, const Eigen::Vector3d& O_w,
                   double radius_px, Projection* out) {
  const Eigen::Vector3d X_w = p.position_at(kf.timestamp);  // a breathing point where it is at the keyframe's time
  const Eigen::Vector3d X_c = S_c_w * X_w;
  const Eigen::Vector3d PO = X_w - O_w;
  const double distance = PO.norm();
  if (!project(kf, p, X_c, distance, radius_px, out)) return false;
  return PO.dot(p.normal) >= 0.5 * distance;
}

}  // namespace

int search_by_sim3(const KeyFrame& kf1, const KeyFrame& kf2, std::vector<MapPointPtr>& matches12, const Sim3& S_1_2,
                   double radius_px) {
  const Sim3 S_2_1 = S_1_2.inverse();
  const std::size_t n1 = kf1.points.size(), n2 = kf2.points.size();
  matches12.resize(n1);
  // Points already matched, on both sides, are not searched again.
  std::vector<bool> matched1(n1, false), matched2(n2, false);
  for (std::size_t i = 0; i < n1; ++i) {
    if (!matches12[i]) continue;
    matched1[i] = true;
    const int i2 = matches12[i]->index_in(kf2.id);
    if (i2 >= 0) matched2[static_cast<std::size_t>(i2)] = true;
  }

  std::vector<int> match1(n1, -1), match2(n2, -1);
  for (std::size_t i1 = 0; i1 < n1; ++i1) {
    const MapPointPtr& p = kf1.points[i1];
    if (!p || p->bad() || matched1[i1]) continue;
    const Eigen::Vector3d X_c2 = S_2_1 * (kf1.T_cw() * p->position_at(kf2.timestamp));
    Projection pr;
    if (!project(kf2, *p, X_c2, X_c2.norm(), radius_px, &pr)) continue;
    match1[i1] = best_feature(kf2, p->descriptor, pr, kOrbThHigh, [](int) { return false; });
  }
  for (std::size_t i2 = 0; i2 < n2; ++i2) {
    const MapPointPtr& p = kf2.points[i2];
    if (!p || p->bad() || matched2[i2]) continue;
    const Eigen::Vector3d X_c1 = S_1_2 * (kf2.T_cw() * p->position_at(kf1.timestamp));
    Projection pr;
    if (!project(kf1, *p, X_c1, X_c1.norm(), radius_px, &pr)) continue;
    match2[i2] = best_feature(kf1, p->descriptor, pr, kOrbThHigh, [](int) { return false; });
  }

  int added = 0;
  for (std::size_t i1 = 0; i1 < n1; ++i1) {
    const int i2 = match1[i1];
    if (i2 < 0 || match2[static_cast<std::size_t>(i2)] != static_cast<int>(i1)) continue;
    const MapPointPtr& p2 = kf2.points[static_cast<std::size_t>(i2)];
    if (!p2 || p2->bad()) continue;
    matches12[i1] = p2;
    ++added;
  }
  return added;
}

int search_by_projection_sim3(const KeyFrame& keyframe, const Sim3& S_c_w, const std::vector<MapPointPtr>& points,
                              std::vector<MapPointPtr>& matched, double radius_px) {
  matched.resize(keyframe.points.size());
  std::set<std::uint64_t> already;
  for (const MapPointPtr& p : matched)
    if (p) already.insert(p->id);
  const Eigen::Vector3d O_w = S_c_w.inverse().t;
  int added = 0;
  for (const MapPointPtr& p : points) {
    if (!p || p->bad() || already.count(p->id) > 0) continue;
    Projection pr;
    if (!project_world(keyframe, *p, S_c_w, O_w, radius_px, &pr)) continue;
    const int idx = best_feature(keyframe, p->descriptor, pr, kOrbThLow,
                                 [&matched](int i) { return matched[static_cast<std::size_t>(i)] != nullptr; });
    if (idx < 0) continue;
    matched[static_cast<std::size_t>(idx)] = p;
    already.insert(p->id);
    ++added;
  }
  return added;
}

int fuse_into_keyframe(const KeyFramePtr& keyframe, const std::vector<MapPointPtr>& points, Map& map,
                       double radius_px) {
  const KeyFrame& kf = *keyframe;
  const Sim3 S_c_w = Sim3::from_isometry(kf.T_cw());
  const Eigen::Vector3d O_w = kf.center();
  int fused = 0;
  for (const MapPointPtr& p : points) {
    if (!p || p->bad() || p->observed_by(kf.id)) continue;
    Projection pr;
    if (!project_world(kf, *p, S_c_w, O_w, radius_px, &pr)) continue;
    const int idx = best_feature(kf, p->descriptor, pr, kOrbThLow, [](int) { return false; });
    if (idx < 0) continue;
    const MapPointPtr existing = keyframe->points[static_cast<std::size_t>(idx)];
    if (existing && !existing->bad()) {
      if (existing == p) continue;
      map.replace_point(existing, p);
    } else {
      map.add_observation(p, keyframe, idx);
    }
    ++fused;
  }
  return fused;
}

}  // namespace mspipe::slam
