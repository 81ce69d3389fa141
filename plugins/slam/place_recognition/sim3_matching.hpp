// Descriptor matching guided by a similarity between two keyframes or
// between a keyframe and a world-to-camera similarity, for loop closing
// (ORB-SLAM's SearchBySim3, SearchByProjection with Scw, and loop fusion).
//
// A similarity S_c_w = (s, R, t) maps world points into a camera frame scaled
// by s; pixels are unchanged by that scale, so projecting with S_c_w is
// projecting with the pose (R, t / s) (Sim3::to_isometry). Call every function with Map::mutex()
// held.
#pragma once

#include <vector>

#include "geometry/sim3.hpp"
#include "tracking/map.hpp"

namespace mspipe::slam {

/// Guided matching between the map points of kf1 and kf2 under S_1_2 (kf2's
/// camera frame into kf1's): each unmatched point of either keyframe is
/// projected into the other and matched to the best descriptor within
/// `radius_px` x level scale at its predicted level (Hamming <= kOrbThHigh);
/// pairs found in both directions are added to `matches12` (feature of kf1 ->
/// point of kf2; existing entries are kept). Returns the number added.
int search_by_sim3(const KeyFrame& kf1, const KeyFrame& kf2, std::vector<MapPointPtr>& matches12, const Sim3& S_1_2,
                   double radius_px);

/// Projects `points` with S_c_w into `keyframe` and matches each one not yet
/// in `matched` (feature -> point, one entry per keyframe feature) to the
/// best free feature within radius_px x level scale, levels [level - 1,
/// level], viewing angle under 60 degrees, Hamming <= kOrbThLow. Returns the
/// number added.
int search_by_projection_sim3(const KeyFrame& keyframe, const Sim3& S_c_w, const std::vector<MapPointPtr>& points,
                              std::vector<MapPointPtr>& matched, double radius_px);

/// Loop fusion: projects `points` into `keyframe` at its current pose; where
/// the best feature (same tests as search_by_projection_sim3) already has a
/// map point, that point is replaced by the projected one (the loop side is
/// the reference), else the observation is added. Returns the number fused
/// or added.
int fuse_into_keyframe(const KeyFramePtr& keyframe, const std::vector<MapPointPtr>& points, Map& map, double radius_px);

}  // namespace mspipe::slam
