#include "place_recognition/relocalizer.hpp"

#include <set>
#include <sstream>
#include <stdexcept>

#include "tracking/orb_matcher.hpp"

namespace mspipe::slam {

std::string RelocalizationOptions::validate() const {
  std::ostringstream why;
  if (min_bow_matches < 4)
    why << "min_bow_matches = " << min_bow_matches << " must be >= 4";
  else if (min_pnp_inliers < 4)
    why << "min_pnp_inliers = " << min_pnp_inliers << " must be >= 4";
  else if (min_inliers < min_pnp_inliers)
    why << "min_inliers = " << min_inliers << " must be >= min_pnp_inliers (" << min_pnp_inliers << ")";
  else if (!(bow_nn_ratio > 0 && bow_nn_ratio <= 1))
    why << "bow_nn_ratio = " << bow_nn_ratio << " must be in (0, 1]";
  else if (pnp_iterations < 1)
    why << "pnp_iterations = " << pnp_iterations << " must be >= 1";
  else if (!(pnp_chi2 > 0))
    why << "pnp_chi2 = " << pnp_chi2 << " must be > 0";
  else if (const std::string e = place.validate(); !e.empty())
    why << "place: " << e;
  return why.str();
}

namespace {

std::set<std::uint64_t> matched_ids(const SlamFrame& frame) {
  std::set<std::uint64_t> ids;
  for (const MapPointPtr& p : frame.points)
    if (p) ids.insert(p->id);
  return ids;
}

void clear_matches(SlamFrame& frame) {
  std::fill(frame.points.begin(), frame.points.end(), nullptr);
  std::fill(frame.outliers.begin(), frame.outliers.end(), false);
}

}  // namespace

BowRelocalizer::BowRelocalizer(const BowVocabulary& vocabulary, const RelocalizationOptions& options)
    : vocabulary_(vocabulary), options_(options) {
  if (const std::string e = options_.validate(); !e.empty()) throw std::invalid_argument("RelocalizationOptions: " + e);
  if (vocabulary_.empty()) throw std::invalid_argument("BowRelocalizer: the vocabulary is empty");
}

RelocalizationStats BowRelocalizer::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return stats_;
}

bool BowRelocalizer::relocalize(SlamFrame& frame, Map& map) {
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.attempts;
  }
  frame.features.compute_bow(vocabulary_);
  frame.points.assign(frame.size(), nullptr);
  frame.outliers.assign(frame.size(), false);
  const bool had_pose = frame.has_pose();
  const Eigen::Isometry3d previous_pose = frame.T_cw();
  for (const KeyFramePtr& kf : relocalization_candidates(frame.features.bow, map, options_.place)) {
    if (try_candidate(frame, kf)) return true;
  }
  clear_matches(frame);
  if (had_pose) frame.set_pose(previous_pose);
  return false;
}

bool BowRelocalizer::try_candidate(SlamFrame& frame, const KeyFramePtr& kf) {
  clear_matches(frame);
  const OrbMatcher bow_matcher(options_.bow_nn_ratio, true);
  std::vector<MapPointPtr> matches;
  if (bow_matcher.search_by_bow(*kf, frame, matches) < options_.min_bow_matches) return false;

  PnpOptions pnp;
  pnp.iterations = options_.pnp_iterations;
  pnp.reprojection_px = options_.pnp_chi2;
  pnp.min_inliers = options_.min_pnp_inliers;
  // A different sequence per frame and candidate, the same in every run.
  pnp.seed = options_.seed ^ (frame.id * 0x9E3779B97F4A7C15ull) ^ (kf->id * 0xC2B2AE3D27D4EB4Full);
  const PnpPoseResult r = pose_from_matches_by_pnp(frame, matches, options_.min_bow_matches, pnp);
  if (r.correspondences < options_.min_bow_matches) return false;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.candidates_tried;
  }
  int good = r.inliers;
  if (!r.pnp_success || good < options_.min_pnp_inliers) return false;

  // Too few: look for the keyframe's other points where the pose puts them.
  const OrbMatcher projection_matcher(0.9, true);
  if (good < options_.min_inliers) {
    const int added = projection_matcher.search_by_projection(frame, *kf, matched_ids(frame), 10.0, 100);
    if (good + added >= options_.min_inliers) {
      good = optimize_frame_pose(frame);
      // Close to the bound: a narrower search with the better pose.
      if (good > 30 && good < options_.min_inliers) {
        drop_pose_outliers(frame);
        const int more = projection_matcher.search_by_projection(frame, *kf, matched_ids(frame), 3.0, 64);
        if (good + more >= options_.min_inliers) good = optimize_frame_pose(frame);
      }
      drop_pose_outliers(frame);
    }
  }
  if (good < options_.min_inliers) return false;

  frame.reference = kf;
  std::lock_guard<std::mutex> lock(stats_mutex_);
  ++stats_.successes;
  stats_.last_inliers = good;
  stats_.last_keyframe = kf->id;
  return true;
}

}  // namespace mspipe::slam
