// Plausibility of a model-to-map registration before the arm acts on it.
// The ICP fitness (the share of map points near the model) is necessary but
// not sufficient: a large model offers locally similar patches that a sparse
// map also fits at a wrong pose (end-to-end bladder pushing, seed 2 with two
// instruments: 144 mm TRE at fitness 0.856, the arm pushed 94 mm from the
// apex). Each check looks at another consequence of a wrong pose:
//
// | name            | value                                                        | fails when      |
// |-----------------|--------------------------------------------------------------|-----------------|
// | fitness         | the transform's fitness                                      | < min_fitness   |
// | rmse            | the transform's inlier RMSE (m)                              | > max_rmse      |
// | tilt            | angle between the model's up carried into the world and up  | > max_tilt_deg  |
// | target_distance | farthest target from its nearest map point (m)              | > max_target_distance |
// | coverage        | share of the map's footprint, seen from the viewpoint, where  | < min_coverage  |
// |                 | the model's visible surface lies at the map's depth          |                 |
// | agreement       | RMS distance between the model moved by the global and by    | > max_disagreement |
// |                 | the fine transform (m)                                       |                 |
// | scene_motion    | RMS of the low-passed, mean-free difference between the SLAM | > max_scene_motion |
// |                 | camera centres and the arm's measured ones (m): a rigid-scene |                 |
// |                 | SLAM rides with moving tissue (breathing), the arm does not,  |                 |
// |                 | so the map (and every target on it) is not where it seems     |                 |
//
// A check whose evidence is missing (no map, no targets, ...) is not evaluated
// and does not fail. Lengths are in metres.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

namespace mspipe::tasks {

struct RegistrationCheckOptions {
  double min_fitness = 0.5;                                   ///< NaN fitness fails unless this is 0
  double max_rmse = std::numeric_limits<double>::infinity();  ///< m; a NaN RMSE passes
  /// A patient lies on the table: the unknown is mostly a turn about the
  /// vertical and a shift. 180 disables the check.
  double max_tilt_deg = 180.0;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  ///< the vertical of the model frame and of the world
  /// The arm goes only where the map has seen tissue: a target farther than
  /// this from every map point is extrapolated from the model alone.
  double max_target_distance = 0.01;
  double min_coverage = 0.5;
  double coverage_distance = 0.006;  ///< m: depth agreement of model and map in a footprint cell
  double coverage_cell = 0.005;      ///< m: the footprint's cell at the map's median depth from the viewpoint
  /// m: the global and fine registrations must agree (ICP refines, it should
  /// not travel far; a long slide means the global result was not its basin).
  double max_disagreement = std::numeric_limits<double>::infinity();
  /// m: the SLAM's camera path may differ from the arm's measured one by this much once their
  /// uncorrelated noise is averaged out (a moving-average window of +-scene_motion_window_s).
  double max_scene_motion = std::numeric_limits<double>::infinity();
  double scene_motion_window_s = 0.5;  ///< > 0
  /// Returns a message naming the field, its value and the violated bound.
  std::string validate() const;
};

/// What a registration is judged on; metres. Empty vectors / unset optionals
/// leave their checks unevaluated.
struct RegistrationEvidence {
  Eigen::Isometry3d T_world_model = Eigen::Isometry3d::Identity();  ///< the fine (final) registration
  double fitness = std::numeric_limits<double>::quiet_NaN();
  double rmse = std::numeric_limits<double>::quiet_NaN();
  std::optional<Eigen::Isometry3d> global;   ///< the global registration ICP started from
  std::vector<Eigen::Vector3d> model;        ///< model points, model frame
  std::vector<Eigen::Vector3d> map;          ///< map points, world
  std::vector<Eigen::Vector3d> targets;      ///< target points, world (from the fine registration)
  std::optional<Eigen::Vector3d> viewpoint;  ///< where the camera observed the map from, world
  /// (time s, camera centre, world): the SLAM's trajectory and the arm's measured camera poses.
  std::vector<std::pair<double, Eigen::Vector3d>> slam_centres, measured_centres;
};

struct RegistrationCheck {
  std::string name;
  double value = std::numeric_limits<double>::quiet_NaN();
  double bound = std::numeric_limits<double>::quiet_NaN();
  bool evaluated = false;
  bool passed = true;  ///< true when not evaluated
};

struct RegistrationVerdict {
  /// In the table's order; every check is listed, evaluated or not.
  std::vector<RegistrationCheck> checks;
  bool passed() const;
  /// The first failed check, or nullptr.
  const RegistrationCheck* first_failure() const;
  const RegistrationCheck* find(const std::string& name) const;
  /// "fitness 0.856 >= 0.85 ok, ..., coverage 0.31 < 0.5 FAILED"; lengths in mm.
  std::string describe() const;
};

/// Whether check `name`'s value and bound are lengths (m; reported in mm).
bool is_length_check(const std::string& name);

RegistrationVerdict check_registration(const RegistrationEvidence& evidence, const RegistrationCheckOptions& options);

/// The scene_motion value alone (see the table): centres associated by time
/// (within 1 ms); NaN with fewer than 10 pairs.
double scene_motion(const std::vector<std::pair<double, Eigen::Vector3d>>& slam,
                    const std::vector<std::pair<double, Eigen::Vector3d>>& measured, double window_s);

/// The coverage value alone (see the table): NaN without map, model or
/// viewpoint; 0 when the model is nowhere in the map's footprint.
double footprint_coverage(const Eigen::Isometry3d& T_world_model, const std::vector<Eigen::Vector3d>& model,
                          const std::vector<Eigen::Vector3d>& map, const Eigen::Vector3d& viewpoint, double cell,
                          double distance);

}  // namespace mspipe::tasks
