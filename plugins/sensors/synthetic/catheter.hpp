// A urinary catheter lying on the tissue and the surgeon's scripted tool that
// grasps it and pulls it up: the scene of the thesis's catheter experiment
// (section 4.2, Fig. 4.7: "the surgeon extracts the catheter with the da
// Vinci arm and pulls it up to the desired position"). Everything is
// analytic, so the ground truth (the marked segment's pose, the tool's pose)
// is exact at any time.
//
// Geometry: a tube of radius r along a centreline c(s), s the arc length at
// rest from the anchor (where it leaves the tissue; right of the prostate by
// default, where the arm can wait beside it) to the free end. At rest c0(s)
// lies on the tissue (riding its breathing). The
// surgeon's tool holds the grasp point s_g from `grasp_s` on; its
// displacement D(t) from the rest position bends the tube as
//   c(s, t) = c0(s, t) + w(s) D(t),  w = smoothstep(0, s_g, s) (1 beyond s_g),
// so the part near the anchor stays down and the part beyond s_g is carried
// rigidly. After a release the grasp point falls back to rest (D goes to 0
// like a free fall in `fall_s`). A marked segment (a checker of dark and
// light bands, 4 sectors around) is the template a tracker can lock on; the
// rest of the tube is plain.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "instruments.hpp"
#include "scene.hpp"

namespace mspipe::synthetic {

/// The surgeon's tool: times in seconds from the first frame, offsets in
/// metres (world axes) from the catheter's grasp point at rest.
struct SurgeonScript {
  Eigen::Vector3d trocar{0.095, -0.06, 0.12};              ///< where its shaft enters (world)
  Eigen::Vector3d park_offset{0.015, -0.010, 0.035};       ///< tip before the approach and after a release
  double approach_s = 1.0;                                 ///< leaves the park position
  double grasp_s = 4.0;                                    ///< jaws closed on the catheter (arrives 0.6 s before)
  double lift_s = 8.0;                                     ///< starts pulling up
  double lift_duration_s = 2.0;                            ///< the pull takes this long
  double lift_m = 0.025;                                   ///< rise of the grasp point
  double release_s = -1.0;                                 ///< < 0: holds it; else opens and the catheter falls
  double fall_s = 0.3;                                     ///< the fall back to rest
  double occlude_s = -1.0;                                 ///< >= 0: before the approach, hovers over the marker
  double occlude_duration_s = 0.8;                         ///< hover time (arrives 0.6 s after occlude_s)
  Eigen::Vector3d occlude_offset{-0.002, -0.0005, 0.006};  ///< hover tip from the marker's centre
};

struct CatheterOptions {
  bool enabled = false;
  Eigen::Vector2d anchor{0.030, 0.004};  ///< world (x, y) where it leaves the tissue
  double heading_deg = -90.0;            ///< direction on the tissue, from world +x towards +y
  double length_m = 0.044;
  double radius_m = 0.0025;        ///< 15 Fr
  double marker_centre_m = 0.030;  ///< arc length of the marked segment's centre
  double marker_length_m = 0.008;
  int marker_bands = 4;
  double grasp_at_m = 0.040;  ///< arc length where the surgeon grasps it
  SurgeonScript surgeon;
  /// Names the field, the value and the bound.
  std::string validate() const;
};

/// The ground truth of one instant.
struct CatheterTruth {
  Eigen::Isometry3d T_world_marker = Eigen::Isometry3d::Identity();  ///< x along the tube, z up (orthogonalised)
  Eigen::Vector3d marker_velocity = Eigen::Vector3d::Zero();         ///< m/s
  Eigen::Vector3d grasp_point = Eigen::Vector3d::Zero();             ///< centreline at s_g (world)
  /// The surgeon tool's tip pose: z along the shaft towards the tip, origin at the tip.
  Eigen::Isometry3d T_world_surgeon_tip = Eigen::Isometry3d::Identity();
  double jaw_opening = 0.0;  ///< rad per jaw
  bool held = false;         ///< the surgeon's tool holds the catheter
  double lift = 0.0;         ///< rise of the marker's centre above its rest position, m
};

class Catheter {
 public:
  /// Throws std::invalid_argument when the options are invalid.
  Catheter(const CatheterOptions& options, const Scene& scene);

  /// Centreline point at arc length s, time t; `breathing` is the scene's
  /// weight-1 breathing offset at t (Scene::breathing_offset).
  Eigen::Vector3d centre(double s, double t, const Eigen::Vector3d& breathing) const;
  /// Unit tangent (towards the free end).
  Eigen::Vector3d tangent(double s, double t, const Eigen::Vector3d& breathing) const;
  /// The grasp point's displacement from rest.
  Eigen::Vector3d displacement(double t) const;
  Eigen::Vector3d surgeon_tip(double t, const Eigen::Vector3d& breathing) const;
  double jaw_opening(double t) const;
  bool held(double t) const;
  CatheterTruth truth(double t, const Eigen::Vector3d& breathing) const;

  /// Appends the tube (material kCatheter, its (s, angle) per vertex in
  /// `surface`) and the surgeon's tool (shaft and jaws).
  void build(double t, const Eigen::Vector3d& breathing, Geometry& out, std::vector<Eigen::Vector2f>& surface) const;
  /// Albedo (BGR, 0-255) of the tube at arc length s and angle a (rad, 0..2 pi; pi/2 is the top at rest).
  Eigen::Vector3f albedo(float s, float angle) const;

  const CatheterOptions& options() const { return options_; }

 private:
  struct Key {
    double t;
    Eigen::Vector3d offset;
  };
  Eigen::Vector3d rest(double s) const;  ///< without breathing
  Eigen::Vector3d script_offset(double t) const;

  CatheterOptions options_;
  const Scene* scene_;
  Eigen::Vector2d heading_;
  Eigen::Vector3d grasp_rest_, marker_rest_;
  std::vector<Key> keys_;
};

}  // namespace mspipe::synthetic
