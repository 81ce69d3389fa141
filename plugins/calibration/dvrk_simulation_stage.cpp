// calibration.dvrk_simulation: the stage adapter over simulate_dvrk() (dvrk_simulation.hpp).
#include <string>

#include "dvrk_simulation.hpp"
#include "mspipe/artifact.hpp"
#include "mspipe/payloads/metrics.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe::calibration {
namespace {

class DvrkSimulationStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("calibration.dvrk_simulation",
                     "Seeded simulation of the thesis's dVRK hand-eye experiments (Tables 3.2-3.4)")
        .description(
            "Simulates an ECM with an RGB-D camera, two PSMs and the ArUco calibration board, calibrates with the "
            "point-based method (point), its Umeyama refinement (point_umeyama) and Tsai (tsai), then runs the "
            "grasping (9 locations), dual-arm circle (radius 10-40 mm) and spiral projection tests. Metrics "
            "<node>.grasping_<method>_{max,mean,std}_mm, .dual_r<radius>_<method>_*, .spiral_<method>_*, "
            ".ecm_handeye_<method>_{rotation_deg,translation_mm}; the tables go to the log and to tables_file.")
        .output<Metrics>("metrics", "every figure, once")
        .param(ParamSpec::integer("seed", 1).min(0).help("random seed (runs are reproducible)"))
        .param(ParamSpec::real("robot_noise_mm", 1.0)
                   .min(0)
                   .unit("mm")
                   .help("3-D RMS error of a touched point and of a kinematic position reading"))
        .param(ParamSpec::real("robot_rotation_noise_deg", 0.1)
                   .min(0)
                   .unit("deg")
                   .help("per-axis error of a kinematic orientation reading"))
        .param(ParamSpec::real("repeatability_mm", 0.05)
                   .min(0)
                   .unit("mm")
                   .help("3-D RMS error of executing a commanded position"))
        .param(ParamSpec::real("depth_noise", 0.02).range(0, 0.5).help("depth noise per sample, fraction of distance"))
        .param(ParamSpec::integer("board_depth_samples", 400).min(1).help("depth samples aligning the board marker"))
        .param(ParamSpec::integer("ring_depth_samples", 100).min(1).help("depth samples of the segmented ring"))
        .param(ParamSpec::integer("marker_depth_samples", 1).min(1).help("depth samples of the spiral's tip marker"))
        .param(ParamSpec::real("pixel_noise_px", 0.3).min(0).unit("px").help("corner / centroid detection noise"))
        .param(ParamSpec::integer("tsai_poses", 10).range(3, 1000).help("calibration motions for Tsai"))
        .param(ParamSpec::text("tables_file", "dvrk_tables.txt").help("artifact: Tables 3.2-3.4 as text"));
  }

  void configure(const Params& p) override {
    o_.seed = static_cast<std::uint64_t>(p.integer("seed"));
    o_.robot_noise_mm = p.real("robot_noise_mm");
    o_.robot_rotation_noise_deg = p.real("robot_rotation_noise_deg");
    o_.repeatability_mm = p.real("repeatability_mm");
    o_.depth_noise = p.real("depth_noise");
    o_.board_depth_samples = static_cast<int>(p.integer("board_depth_samples"));
    o_.ring_depth_samples = static_cast<int>(p.integer("ring_depth_samples"));
    o_.marker_depth_samples = static_cast<int>(p.integer("marker_depth_samples"));
    o_.pixel_noise_px = p.real("pixel_noise_px");
    o_.tsai_poses = static_cast<int>(p.integer("tsai_poses"));
    tables_file_ = p.text("tables_file");
    context().expect_items(1);
  }

  Flow process(const Inputs&, Outputs& out) override {
    if (done_) return Flow::kEndOfStream;
    done_ = true;
    auto& ctx = context();
    const DvrkSimulationResult r = simulate_dvrk(o_);
    Metrics m;
    auto put = [&](const std::string& key, double value) {
      ctx.metric(key, value);
      m.values.emplace_back(key, value);
    };
    auto stats = [&](const std::string& prefix, const ErrorStats& s) {
      put(prefix + "_max_mm", s.max);
      put(prefix + "_mean_mm", s.mean);
      put(prefix + "_std_mm", s.std);
    };
    for (const auto& [name, method] : r.methods) {
      stats("grasping_" + name, method.grasping);
      for (const auto& [radius, s] : method.dual_arm) stats("dual_r" + std::to_string(radius) + "_" + name, s);
      stats("spiral_" + name, method.spiral);
      put("ecm_handeye_" + name + "_rotation_deg", method.ecm_handeye_rotation_deg);
      put("ecm_handeye_" + name + "_translation_mm", method.ecm_handeye_translation_mm);
    }
    const std::string tables = r.tables();
    ctx.info("\n" + tables);
    AtomicFile f(ctx.artifact_path(tables_file_));
    f.stream() << "dVRK hand-eye simulation, seed " << o_.seed << "\n\n" << tables;
    f.commit();
    out.emit("metrics", std::move(m), 0.0);
    return Flow::kContinue;
  }

 private:
  DvrkSimulationOptions o_;
  std::string tables_file_;
  bool done_ = false;
};

}  // namespace
}  // namespace mspipe::calibration

MSPIPE_STAGE(mspipe::calibration::DvrkSimulationStage)
