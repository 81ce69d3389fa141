// A seeded simulation of the thesis's dVRK calibration experiments (chapter 3):
// an ECM carrying an RGB-D camera, two PSMs, the ArUco calibration board, then
// the three validation tests, each for the point-based method (the thesis's),
// its Umeyama refinement, and Tsai's AX=XB (cv::calibrateHandEye, TSAI):
//   grasping at 9 board locations (Table 3.2), dual-arm circles of radius
//   10-40 mm (Table 3.3), spiral 2D/3D projection (Table 3.4).
//
// Model (mm, world = the board frame):
//   * the camera sees the board's central marker (PnP on its corners with
//     pixel noise, averaged over `marker_views` frames: the thesis waits for
//     "a stable pose of the ArUco marker"), its distance aligned on the depth
//     map (2% per sample, averaged over `board_depth_samples`); the reference dots and the
//     point above come from that pose and the board's radius (section 3.2.2);
//   * each arm touches the dots with `robot_noise_mm` (3-D RMS) error, and is
//     lifted to an arbitrary point above the board (it only fixes the sign);
//   * Tsai (the thesis's comparison, section 3.4): Tsai replaces only the
//     hand-eye step (3.2.3, T_ecm^cam); the arms' base-to-world frames come
//     from the same touching (3.2.1) as for the point method. Its inputs: the
//     ECM moved to `tsai_poses` poses about its remote centre of motion (yaw,
//     pitch about the RCM, roll about the shaft, all within
//     +-`tsai_rotation_deg`, insertion +-`tsai_translation_mm`), the board
//     kept in view; each pose's kinematic reading (`robot_noise_mm`,
//     `robot_rotation_noise_deg`) and the board marker's pose as seen then
//     (the same observation as the camera calibration's). The tests then map the camera
//     into the world through the tree world <- ECM base (ECM touching) <- ECM
//     tip (the reading at the viewing pose) <- camera (Tsai's X);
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
  double tsai_rotation_deg = 20.0;    ///< range of the ECM's calibration rotations (yaw, pitch, roll)
  double tsai_translation_mm = 20.0;  ///< and insertions
  double ecm_rcm_mm = 150.0;          ///< the ECM tip's distance from its remote centre of motion
  int marker_views = 10;              ///< frames averaged per board-marker pose (calibration, each Tsai pose)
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

/// Every figure of one method by name: grasping_{max,mean,std}_mm,
/// dual_r<radius>_{max,mean,std}_mm, spiral_{max,mean,std}_mm,
/// ecm_handeye_{rotation_deg,translation_mm}, psm1_base_{rotation_deg,translation_mm}.
std::map<std::string, double> dvrk_figures(const DvrkMethodResult& m);

/// The figures over several seeds (seed, seed + 1, ...): for each method and
/// figure name (dvrk_figures), max / mean / std over the seeds.
struct DvrkSeedSummary {
  std::uint64_t first_seed = 1;
  int seeds = 0;
  std::map<std::string, std::map<std::string, ErrorStats>> methods;
  /// Tables 3.2-3.4 as mean +- std over the seeds, beside the thesis's numbers.
  std::string tables() const;
};

/// Runs simulate_dvrk for `seeds` consecutive seeds from options.seed (>= 1).
DvrkSeedSummary simulate_dvrk_seeds(const DvrkSimulationOptions& options, int seeds);

/// Runs the three tests. Deterministic for a seed. Throws std::invalid_argument
/// for invalid options (fewer than 3 dots or Tsai poses, negative noise, no marker views, ...).
DvrkSimulationResult simulate_dvrk(const DvrkSimulationOptions& options);

/// The method names in table order.
const std::vector<std::string>& dvrk_methods();

}  // namespace mspipe::calibration
