// The homography between two consecutive frames by RANSAC, for the epipolar
// test's model choice (GRIC: is the camera's motion between the frames a
// rotation, F degenerate?). It runs every frame on ~500-1000 matches, so its
// cost is part of the filter's.
//
// What makes it cheap without changing what it finds:
// - a hypothesis is scored on the matches in a fixed random order and
//   abandoned as soon as it has more outliers than the best one so far has
//   (one that cannot win is not scored to the end); a sample holding a
//   moving or mismatched point mostly fails within a few dozen matches;
// - hypotheses given by the caller (the previous frame's H: the camera moves
//   smoothly) are scored first: the adaptive iteration count starts from
//   their inlier ratio rather than from max_iterations, and every sample
//   that cannot beat them is abandoned early from the first one on;
// - the best hypothesis is refined by least squares on its inliers while
//   that adds inliers (LO-RANSAC, Chum et al. 2003), in place of OpenCV's
//   Levenberg-Marquardt pass over all of them: the iteration count then
//   follows the refined, larger inlier ratio;
// - the 4-point solver works in Hartley-normalised coordinates on fixed-size
//   Eigen matrices (no allocation per sample).
// The answer is the hypothesis with the most inliers, as in plain RANSAC.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace mspipe::slam {

struct HomographyRansacOptions {
  double threshold_px = 1.25;  ///< inlier: transfer error |x_current - H x_previous| at most this, > 0
  double confidence = 0.999;   ///< probability of drawing one outlier-free sample, (0, 1)
  int max_iterations = 1000;   ///< samples drawn at most, >= 1
  std::uint64_t seed = 1;      ///< the sampler's seed: a seed gives the same answer on every platform
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct HomographyRansacResult {
  bool found = false;                           ///< false: fewer than 4 matches or no non-degenerate sample
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();  ///< x_current ~ H x_previous (pixels), unit Frobenius norm
  int inliers = 0;                              ///< matches within threshold_px of their transfer under H
  int iterations = 0;                           ///< samples drawn
  bool from_hypothesis = false;                 ///< H is (refined from) one of the caller's hypotheses
};

/// RANSAC over 4-point samples after scoring `hypotheses` (any 3x3 matrices;
/// zero or non-finite ones are skipped). `previous[i]` and `current[i]` are
/// one match. Deterministic. Throws std::invalid_argument when the sizes
/// differ or the options are invalid (the message names the value).
HomographyRansacResult homography_ransac(const std::vector<Eigen::Vector2d>& previous,
                                         const std::vector<Eigen::Vector2d>& current,
                                         const HomographyRansacOptions& options,
                                         const std::vector<Eigen::Matrix3d>& hypotheses = {});

/// The homography through 4 matches (unit Frobenius norm); false when three
/// of them are (nearly) collinear in either image.
bool four_point_homography(const std::array<Eigen::Vector2d, 4>& previous,
                           const std::array<Eigen::Vector2d, 4>& current, Eigen::Matrix3d& H);

}  // namespace mspipe::slam
