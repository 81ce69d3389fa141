// A seeded simulation of the thesis's dVRK calibration experiments (chapter 3):
// an ECM carrying an RGB-D camera, two PSMs, the ArUco calibration board, then
// the three validation tests, each for the point-based method (the thesis's),
// its Umeyama refinement, and Tsai's AX=XB (cv::calibrateHandEye, TSAI):
//   grasping at 9 board locations (Table 3.2), dual-arm circles of radius
//   10-40 mm (Table 3.3), spiral 2D/3D projection (Table 3.4).
//
// Model (mm, world = the board frame):
//   * the camera sees the board's central marker (PnP on its corners with
//     pixel noise), its depth aligned on the depth map (2% of the distance per
//     sample, averaged over `board_depth_samples`); the reference dots and the
//     point above come from that pose and the board's radius (section 3.2.2);
//   * each arm touches the dots with `robot_noise_mm` (3-D RMS) error, and is
//     lifted to an arbitrary point above the board (it only fixes the sign);
//   * Tsai, ECM (eye-in-hand): `tsai_poses` ECM poses around the viewing pose,
//     kinematics with `robot_noise_mm` and `robot_rotation_noise_deg` error,
//     the board marker's pose each time; PSMs (eye-to-hand): a marker of side
//     `tip_marker_mm` on each PSM tip (unknown offset), `tsai_poses` poses,
//     the marker's pose each time; world = the board marker's pose;
//   * commanded motions are executed with `repeatability_mm` (3-D RMS) error;
//     the ring (grasping) is located from `ring_depth_samples` depth samples,
//     the spiral's tip marker from `marker_depth_samples`.
// Metrics as in the thesis: grasping = |reached - ring|; dual arm = deviation of
// the PSM1-PSM2 difference from its mean per radius; spiral = |kinematics -
// camera|, both mapped into the world with the method's calibration.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mspipe::calibration {

struct DvrkSimulationOptions {
  std::uint64_t seed = 1;
  double robot_noise_mm = 1.0;            ///< 3-D RMS of a touched point / a kinematic position reading
  double robot_rotation_noise_deg = 0.1;  ///< per axis, of a kinematic orientation reading (Tsai's input)
  double repeatability_mm = 0.05;         ///< 3-D RMS of executing a commanded position
  double depth_noise = 0.02;              ///< fraction of the distance, per depth sample (RealSense D435)
  int board_depth_samples = 400;          ///< depth samples aligning the board marker's pose
  int ring_depth_samples = 100;           ///< depth samples of the segmented ring
  int marker_depth_samples = 1;           ///< depth samples of the spiral's tip marker
  double pixel_noise_px = 0.3;            ///< corner / centroid detection noise
  double camera_distance_mm = 250.0;      ///< camera above the board
  double board_marker_mm = 40.0;
  double board_radius_mm = 50.0;  ///< the thesis's board
  int board_dots = 8;
  double above_mm = 50.0;
  int tsai_poses = 10;
  double tsai_rotation_deg = 20.0;    ///< range of the calibration motions' rotations
  double tsai_translation_mm = 20.0;  ///< and translations
  double tip_marker_mm = 20.0;        ///< the marker on the PSM tips for Tsai's eye-to-hand
  int tip_marker_depth_samples = 50;  ///< depth samples aligning that marker's pose
  int grasp_repetitions = 10;         ///< per location (the thesis: ten)
  int spiral_points = 300;
};

struct ErrorStats {
  double max = 0, mean = 0, std = 0;
  int count = 0;
};

/// Max, mean and (population) standard deviation.
ErrorStats error_stats(const std::vector<double>& errors);

struct DvrkMethodResult {
  ErrorStats grasping;                  ///< Table 3.2
  std::map<int, ErrorStats> dual_arm;   ///< Table 3.3, by radius (mm)
  ErrorStats spiral;                    ///< Table 3.4
  double ecm_handeye_rotation_deg = 0;  ///< the camera-to-ECM estimate against the truth
  double ecm_handeye_translation_mm = 0;
  double psm1_base_rotation_deg = 0;  ///< PSM1 base-to-camera against the truth
  double psm1_base_translation_mm = 0;
};

struct DvrkSimulationResult {
  /// "point" (the thesis's plane frames), "point_umeyama", "tsai".
  std::map<std::string, DvrkMethodResult> methods;
  /// Tables 3.2-3.4 as text, beside the thesis's numbers.
  std::string tables() const;
};

/// Runs the three tests. Deterministic for a seed. Throws std::invalid_argument
/// for invalid options (fewer than 3 dots or Tsai poses, negative noise, ...).
DvrkSimulationResult simulate_dvrk(const DvrkSimulationOptions& options);

/// The method names in table order.
const std::vector<std::string>& dvrk_methods();

}  // namespace mspipe::calibration
