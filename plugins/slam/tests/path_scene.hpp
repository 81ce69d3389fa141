// Ground truth for the place-recognition tests: the synthetic endoscopic
// scene (plugins/sensors/synthetic, no instruments, no breathing) rendered
// from any camera pose, a closed camera path over the cavity floor, a
// vocabulary trained on another tissue texture, and a mapper that builds a
// SLAM map from rendered frames with ground-truth poses and depth (exact
// points, data association by projection within a sliding window of
// keyframes, so a revisited place gets duplicate points as in a real run),
// optionally with a synthetic drift that grows along the path.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "features/bow_vocabulary.hpp"
#include "features/orb_extractor.hpp"
#include "geometry/sim3.hpp"
#include "mspipe/payloads/camera_model.hpp"
#include "scene.hpp"
#include "texture.hpp"
#include "tracking/map.hpp"
#include "tracking/slam_frame.hpp"

namespace mspipe::slam::testing {

/// The scene from an arbitrary pose: BGR image with a headlight and depth.
class PathRenderer {
 public:
  explicit PathRenderer(std::uint64_t texture_seed = 1, int width = 640, int height = 480, double hfov_deg = 55.0);
  const CameraModel& camera() const { return camera_; }
  /// `depth` (CV_32FC1 m, 0 where nothing) may be null.
  void render(const Eigen::Isometry3d& T_world_camera, cv::Mat* colour, cv::Mat* depth) const;

 private:
  synthetic::Scene scene_;
  synthetic::TissueTexture texture_;
  CameraModel camera_;
  std::vector<Eigen::Vector2f> uv_;
};

/// An ellipse over the cavity floor (world z up), the camera looking down with
/// a gentle wobble, climbing and turning a little per turn, so that theta =
/// 2 pi revisits the start from 3 mm higher and 4 degrees turned (a loop,
/// not a replay). `dz` lifts the camera and `roll_deg` turns it about its
/// optical axis (views of the same place from another time).
struct LoopPath {
  double a = 0.035, b = 0.028;  ///< semi-axes (m), centred on the cavity
  double height = 0.07;         ///< above the floor (m)
  double wobble_deg = 5.0;
  double climb_per_turn = 0.003;  ///< m
  double roll_per_turn_deg = 4.0;
  Eigen::Isometry3d pose(double theta, double dz = 0.0, double roll_deg = 0.0) const;  ///< T_world_camera
};

/// The committed vocabulary (plugins/slam/vocabulary/orb_k10_l4.msvoc); when
/// it is missing, one (k 10, L 4) trained once per process on frames of
/// another tissue texture (seed 7), so test images are not in its training set.
const BowVocabulary& test_vocabulary();

/// The camera of the tests' SLAM frames: `baseline_m` 0 for monocular.
std::shared_ptr<const SlamCamera> test_camera(const CameraModel& model, double baseline_m);
std::shared_ptr<const ScalePyramid> test_pyramid();
const OrbExtractor& test_extractor();

/// A rendered view, cached for the process (the tests revisit the same poses).
struct RenderedView {
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  cv::Mat colour, depth;
};
const RenderedView& render_on_path(const LoopPath& path, double theta, double dz = 0.0, double roll_deg = 0.0);
/// The renderer of the test texture (seed 1).
const PathRenderer& test_renderer();

/// A frame as the SLAM builds it (monocular, or RGB-D when depth is given).
SlamFrame make_frame(std::uint64_t id, double timestamp, const cv::Mat& colour, const cv::Mat& depth,
                     const std::shared_ptr<const SlamCamera>& camera);

/// Builds a map from frames with known poses (see the file comment). Drift:
/// each keyframe is placed, and its new points created, as the previous
/// keyframe's frame of reference (the similarity mapping the true positions of
/// the points it created onto their current ones) followed by `increment`. So
/// drift that grows from keyframe to keyframe gives a locally consistent,
/// globally bent map, as odometry does, and after a loop correction the next
/// keyframes continue from the corrected map, as tracking would.
class GroundTruthMapper {
 public:
  GroundTruthMapper(Map& map, const BowVocabulary& vocabulary, std::size_t window = 5);
  /// `depth`: the ground-truth depth image of the frame (points come from it
  /// in every mode). Returns the keyframe, already in the map and database.
  KeyFramePtr add(SlamFrame frame, const cv::Mat& depth, const Eigen::Isometry3d& T_world_camera,
                  const Sim3& increment = Sim3());
  /// Ground-truth T_world_camera of each keyframe made here, by id.
  const std::map<std::uint64_t, Eigen::Isometry3d>& truth() const { return truth_; }
  /// Ground-truth position of a map point made here.
  const Eigen::Vector3d& point_truth(std::uint64_t id) const { return point_truth_.at(id); }
  /// Also knows the points `other` made (a second map of the Atlas, whose
  /// keyframes observe the first map's points once they are merged).
  void know_points_of(const GroundTruthMapper& other) {
    point_truth_.insert(other.point_truth_.begin(), other.point_truth_.end());
  }

 private:
  Map& map_;
  const BowVocabulary& vocabulary_;
  std::size_t window_;
  std::deque<KeyFramePtr> recent_;
  std::map<std::uint64_t, Eigen::Vector3d> point_truth_;
  std::map<std::uint64_t, Eigen::Isometry3d> truth_;
};

/// A map along LoopPath built keyframe by keyframe with GroundTruthMapper.
struct LoopMapOptions {
  LoopPath path;
  int keyframes_per_turn = 32;
  double turns = 1.0;
  bool rgbd = true;  ///< false: monocular frames (points still from the true depth)
  // Drift reached at the last keyframe (see drift_at), growing linearly.
  double drift_angle_deg = 0.0;
  Eigen::Vector3d drift_shift = Eigen::Vector3d::Zero();
  double drift_scale = 1.0;
};
/// `after_each(kf)` runs after each keyframe is added (without the map lock).
std::vector<KeyFramePtr> build_loop_map(GroundTruthMapper& mapper, const LoopMapOptions& options,
                                        const std::function<void(const KeyFramePtr&)>& after_each = {});

/// RMSE of matched positions after the best rigid (or similarity) alignment.
double ate_rmse(const std::vector<Eigen::Vector3d>& estimate, const std::vector<Eigen::Vector3d>& truth, bool sim3);

/// The keyframe trajectory's ATE against the mapper's ground truth (live keyframes).
double keyframe_ate(const Map& map, const GroundTruthMapper& mapper, bool sim3);

/// A similarity that grows linearly with `progress` in [0, 1]: at 1 a rotation of
/// `angle_deg` about the vertical through `centre`, a shift `shift` and scale `scale`.
Sim3 drift_at(double progress, double angle_deg, const Eigen::Vector3d& shift, double scale,
              const Eigen::Vector3d& centre = Eigen::Vector3d::Zero());

}  // namespace mspipe::slam::testing
