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
            ".ecm_handeye_<method>_{rotation_deg,translation_mm} for `seed`; over `seeds` consecutive seeds from "
            "`seed`, "
            "<node>.seeds_<method>_<figure>_{mean,std,max} (e.g. seeds_tsai_grasping_mean_mm_mean: the mean over the "
            "seeds of each run's mean grasping error). Both sets of tables go to the log and to tables_file.")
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
        .param(ParamSpec::integer("tsai_poses", 10).range(3, 1000).help("ECM calibration poses for Tsai"))
        .param(ParamSpec::real("tsai_rotation_deg", 20.0)
                   .range(0.5, 45)
                   .unit("deg")
                   .help("range of the ECM's Tsai motions (yaw, pitch about the RCM, roll about the shaft)"))
        .param(ParamSpec::integer("marker_views", 10)
                   .range(1, 1000)
                   .help("frames averaged per board-marker pose (calibration view and each Tsai pose)"))
        .param(ParamSpec::integer("seeds", 10).range(1, 1000).help("seeds summarised (seed, seed + 1, ...)"))
        .param(ParamSpec::artifact("tables_file", "dvrk_tables.txt").help("artifact: Tables 3.2-3.4 as text"));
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
    o_.tsai_rotation_deg = p.real("tsai_rotation_deg");
    o_.marker_views = static_cast<int>(p.integer("marker_views"));
    seeds_ = static_cast<int>(p.integer("seeds"));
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
    for (const auto& [name, method] : r.methods) {
      const auto figures = dvrk_figures(method);
      for (const auto& [key, value] : figures) {
        if (key.rfind("psm1_base_", 0) == 0) continue;  // only in the tables
        put(metric_name(key, name), value);
      }
    }
    const DvrkSeedSummary summary = simulate_dvrk_seeds(o_, seeds_);
    for (const auto& [name, figures] : summary.methods)
      for (const auto& [key, s] : figures) {
        put("seeds_" + name + "_" + key + "_mean", s.mean);
        put("seeds_" + name + "_" + key + "_std", s.std);
        put("seeds_" + name + "_" + key + "_max", s.max);
      }
    const std::string tables = r.tables() + "\n" + summary.tables();
    ctx.info("\n" + tables);
    AtomicFile f(ctx.artifact_path(tables_file_));
    f.stream() << "dVRK hand-eye simulation, seed " << o_.seed << "\n\n" << tables;
    f.commit();
    out.emit("metrics", std::move(m), 0.0);
    return Flow::kContinue;
  }

 private:
  // The per-seed metric names kept from before: grasping_<method>_max_mm, dual_r10_<method>_mean_mm,
  // ecm_handeye_<method>_rotation_deg: the method goes after the test's name.
  static std::string metric_name(const std::string& key, const std::string& method) {
    const std::size_t cut = key.rfind("ecm_handeye_", 0) == 0 ? 11
                            : key.rfind("dual_r", 0) == 0     ? key.find('_', 5)
                                                              : key.find('_');
    return key.substr(0, cut) + "_" + method + key.substr(cut);
  }

  DvrkSimulationOptions o_;
  int seeds_ = 10;
  std::string tables_file_;
  bool done_ = false;
};

}  // namespace
}  // namespace mspipe::calibration

MSPIPE_STAGE(mspipe::calibration::DvrkSimulationStage)
