// Stage adapter of the synthetic endoscope (the renderer is SyntheticEndoscope).
#include <algorithm>
#include <chrono>
#include <memory>
#include <thread>

#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/mesh.hpp"
#include "mspipe/payloads/point_cloud.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/payloads/tracked_object.hpp"
#include "mspipe/plugin.hpp"
#include "mspipe/realtime_pacer.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::synthetic {
namespace {

class SyntheticEndoscopeStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec(
               "sensors.synthetic_endoscope",
               "Deterministic synthetic laparoscopic scene (RCM endoscope, breathing, instruments) with ground truth")
        .description(
            "Renders a textured pelvic cavity carrying the Table 7.1 labels from an endoscope pivoting about a "
            "remote centre of motion. Ground truth comes from the generator's own geometry. The `tof` frame holds "
            "only depth; its T_left_right is the ToF camera's pose in the colour camera's frame.")
        .output<Frame>("frames", "BGR image (+right when stereo), depth (m), labels (Table 7.1 ids), instrument mask")
        .output<Frame>("tof", "ToF depth 224x171 (m, 0 = invalid); T_left_right = ToF pose in the colour camera")
        .output<CameraPose>("groundtruth", "T_world_camera of the left camera")
        .output<CameraPose>("kinematics", "the arm's kinematic camera pose: ground truth plus noise")
        .output<PointCloud>("points", "deformed world positions of a fixed vertex subset, same order every frame")
        .output<TriangleMesh>("mesh", "undeformed labelled scene (pre-operative model), once with the first frame")
        .output<TrackedObject>("catheter",
                               "with catheter on, for evaluation only: the marked segment's centre on the tube's axis "
                               "(world, m), its velocity and its pixel in the left image")
        .output<CameraPose>("catheter_pose", "with catheter on: T_world_marker (x along the tube, z up)")
        .output<CameraPose>("surgeon_tool", "with catheter on: the surgeon tool's tip (z along the shaft)")
        .param(ParamSpec::integer("frames", 300).min(0).help("number of frames"))
        .param(
            ParamSpec::real("rate_hz", 30).greater_than(0).max(1000).unit("Hz").help("frame k is stamped k / rate_hz"))
        .param(ParamSpec::integer("width", 640).range(16, 4096).unit("px").help("colour image width"))
        .param(ParamSpec::integer("height", 480).range(16, 4096).unit("px").help("colour image height"))
        .param(
            ParamSpec::real("hfov_deg", 55).range(10, 150).unit("deg").help("horizontal field of view (when fx is 0)"))
        .param(ParamSpec::real("fx", 0).range(0, 1e5).unit("px").help("focal length; 0: from hfov_deg"))
        .param(ParamSpec::real("fy", 0).range(0, 1e5).unit("px").help("focal length; 0: equal to fx"))
        .param(
            ParamSpec::integer("seed", 1).min(0).help("seed of texture, instruments and noise (runs are reproducible)"))
        .param(ParamSpec::flag("stereo", false).help("also render the right image"))
        .param(ParamSpec::real("baseline_m", 0.0215)
                   .range(0.001, 0.1)
                   .unit("m")
                   .help("stereo baseline (SARAScope 21.5 mm)"))
        .param(ParamSpec::flag("texture", true).help("vessels and mottling; false: flat organ colours"))
        .param(ParamSpec::flag("specular", true).help("specular highlights"))
        .param(ParamSpec::flag("breathing", false).help("breathing deformation, eq. 7.1"))
        .param(ParamSpec::real("breathing_rate_hz", 0.25)
                   .range(0.01, 2)
                   .unit("Hz")
                   .help("breathing frequency (0.25 Hz = 15 breaths/min)"))
        .param(ParamSpec::real("breathing_amplitude_m", 0.004).range(0, 0.05).unit("m").help("breathing amplitude a"))
        .param(ParamSpec::reals("breathing_direction", {0, 0, 1})
                   .length(3, 3)
                   .range(-1, 1)
                   .help("breathing direction (world, normalised)"))
        .param(ParamSpec::real("breathing_phase_rad", 0).range(-10, 10).unit("rad").help("breathing phase phi"))
        .param(ParamSpec::real("breathing_phase_noise_rad", 0)
                   .range(0, 3.2)
                   .unit("rad")
                   .help("std of the per-frame phase noise"))
        .param(ParamSpec::integer("instruments", 2).range(0, 6).help("number of instruments"))
        .param(ParamSpec::real("instrument_clearance_m", 0.008)
                   .range(0.003, 0.05)
                   .unit("m")
                   .help("lowest mean height of the instrument tips above the tissue (each in [this, this + 6 mm]); "
                         "higher tips are nearer the endoscope and cover more of the view"))
        .param(ParamSpec::real("instrument_spread", 1.0)
                   .range(-2, 2)
                   .help("scales the tips' mean distance from the view's midline (below 1: nearer its centre)"))
        .param(ParamSpec::real("kinematic_translation_std_m", 0.001)
                   .range(0, 0.1)
                   .unit("m")
                   .help("per-axis translation noise of `kinematics`"))
        .param(ParamSpec::real("kinematic_rotation_std_deg", 0.2)
                   .range(0, 20)
                   .unit("deg")
                   .help("per-axis rotation noise of `kinematics`"))
        .param(ParamSpec::flag("tof", true).help("render the ToF depth"))
        .param(ParamSpec::real("tof_noise_std_m", 0.001).range(0, 0.05).unit("m").help("ToF depth noise std"))
        .param(ParamSpec::integer("gt_points", 2000).range(0, 1000000).help("number of vertices in `points`"))
        .param(ParamSpec::real("pivot_amplitude_deg", 8)
                   .range(0, 30)
                   .unit("deg")
                   .help("endoscope yaw/pitch oscillation about the RCM"))
        .param(ParamSpec::real("roll_amplitude_deg", 5)
                   .range(0, 30)
                   .unit("deg")
                   .help("endoscope roll oscillation about its shaft"))
        .param(ParamSpec::real("insertion_amplitude_m", 0.01)
                   .range(0, 0.03)
                   .unit("m")
                   .help("endoscope insertion oscillation"))
        .param(ParamSpec::reals("rcm", {0.0, -0.05, 0.16})
                   .length(3, 3)
                   .range(-0.5, 0.5)
                   .unit("m")
                   .help("the endoscope's remote centre of motion (world)"))
        .param(ParamSpec::real("tilt_deg", 12).range(-45, 45).unit("deg").help("mean tilt of its shaft towards +y"))
        .param(ParamSpec::real("motion_period_s", 12)
                   .greater_than(0)
                   .unit("s")
                   .help("period of the endoscope's pitch oscillation"))
        .param(ParamSpec::flag("catheter", false)
                   .help("a marked catheter on the tissue and the surgeon's tool that grasps it and pulls it up"))
        .param(ParamSpec::reals("catheter_anchor", {0.030, 0.004})
                   .length(2, 2)
                   .range(-0.09, 0.09)
                   .unit("m")
                   .help("world (x, y) where the catheter leaves the tissue"))
        .param(ParamSpec::real("catheter_heading_deg", -90).range(-180, 180).unit("deg").help("from world +x to +y"))
        .param(ParamSpec::real("surgeon_approach_s", 1.0).min(0).unit("s").help("the surgeon's tool leaves its park"))
        .param(ParamSpec::real("surgeon_grasp_s", 4.0).min(0).unit("s").help("its jaws close on the catheter"))
        .param(ParamSpec::real("surgeon_lift_s", 8.0).min(0).unit("s").help("it starts pulling the catheter up"))
        .param(ParamSpec::real("surgeon_lift_duration_s", 2.0).greater_than(0).unit("s").help("the pull's duration"))
        .param(ParamSpec::real("surgeon_lift_mm", 25).range(0, 100).unit("mm").help("rise of the grasped point"))
        .param(ParamSpec::real("surgeon_release_s", -1).unit("s").help("it lets the catheter fall back (< 0: never)"))
        .param(ParamSpec::real("surgeon_occlude_s", -1)
                   .unit("s")
                   .help("before its approach it hovers over the marked segment, hiding it (< 0: never)"))
        .param(ParamSpec::real("surgeon_occlude_duration_s", 0.8).greater_than(0).unit("s").help("the hover's time"))
        .param(ParamSpec::flag("realtime", false).help("pace frames at rate_hz instead of as fast as possible"));
  }

  void configure(const Params& p) override {
    SyntheticEndoscopeOptions o;
    o.width = static_cast<int>(p.integer("width"));
    o.height = static_cast<int>(p.integer("height"));
    o.hfov_deg = p.real("hfov_deg");
    o.fx = p.real("fx");
    o.fy = p.real("fy");
    o.rate_hz = p.real("rate_hz");
    o.seed = static_cast<std::uint64_t>(p.integer("seed"));
    o.stereo = p.flag("stereo");
    o.baseline_m = p.real("baseline_m");
    o.texture = p.flag("texture");
    o.specular = p.flag("specular");
    o.breathing.enabled = p.flag("breathing");
    o.breathing.rate_hz = p.real("breathing_rate_hz");
    o.breathing.amplitude_m = p.real("breathing_amplitude_m");
    const std::vector<double>& d = p.reals("breathing_direction");
    o.breathing.direction = Eigen::Vector3d(d[0], d[1], d[2]);
    if (o.breathing.enabled && o.breathing.direction.norm() < 1e-9)
      throw ConfigError("breathing_direction must not be zero when breathing is on");
    o.breathing.phase_rad = p.real("breathing_phase_rad");
    o.breathing.phase_noise_std_rad = p.real("breathing_phase_noise_rad");
    o.instruments = static_cast<int>(p.integer("instruments"));
    o.instrument_clearance_m = p.real("instrument_clearance_m");
    o.instrument_spread = p.real("instrument_spread");
    o.kinematic_translation_std_m = p.real("kinematic_translation_std_m");
    o.kinematic_rotation_std_deg = p.real("kinematic_rotation_std_deg");
    o.tof = p.flag("tof");
    o.tof_noise_std_m = p.real("tof_noise_std_m");
    o.gt_points = static_cast<int>(p.integer("gt_points"));
    o.motion.pivot_amplitude_deg = p.real("pivot_amplitude_deg");
    o.motion.insertion_amplitude_m = p.real("insertion_amplitude_m");
    o.motion.roll_amplitude_deg = p.real("roll_amplitude_deg");
    o.motion.period_s = p.real("motion_period_s");
    const std::vector<double>& rcm = p.reals("rcm");
    o.motion.rcm = Eigen::Vector3d(rcm[0], rcm[1], rcm[2]);
    o.motion.tilt_deg = p.real("tilt_deg");
    o.catheter.enabled = p.flag("catheter");
    const std::vector<double>& a = p.reals("catheter_anchor");
    o.catheter.anchor = Eigen::Vector2d(a[0], a[1]);
    o.catheter.heading_deg = p.real("catheter_heading_deg");
    SurgeonScript& k = o.catheter.surgeon;
    k.approach_s = p.real("surgeon_approach_s");
    k.grasp_s = p.real("surgeon_grasp_s");
    k.lift_s = p.real("surgeon_lift_s");
    k.lift_duration_s = p.real("surgeon_lift_duration_s");
    k.lift_m = p.real("surgeon_lift_mm") * 1e-3;
    k.release_s = p.real("surgeon_release_s");
    k.occlude_s = p.real("surgeon_occlude_s");
    k.occlude_duration_s = p.real("surgeon_occlude_duration_s");
    if (o.catheter.enabled)
      if (auto problem = o.catheter.validate()) throw ConfigError(context().node_name() + ": " + *problem);
    generator_ = std::make_unique<SyntheticEndoscope>(o);
    count_ = static_cast<std::uint64_t>(p.integer("frames"));
    realtime_ = p.flag("realtime");
    context().expect_items(count_);
  }

  Flow process(const Inputs&, Outputs& out) override {
    if (index_ >= count_ || context().stop_requested()) return Flow::kEndOfStream;
    if (realtime_) pacer_.wait_until_due(generator_->timestamp(index_));
    SyntheticSample s = generator_->render(index_);
    const double t = s.frame.timestamp;
    if (index_ == 0) out.emit("mesh", std::make_shared<const TriangleMesh>(generator_->preoperative_mesh()), t);
    // How much of the view the instruments cover (the 10-40 %), from the generator's own mask.
    if (!s.frame.mask.empty()) {
      const double fraction =
          static_cast<double>(cv::countNonZero(s.frame.mask)) / static_cast<double>(s.frame.mask.total());
      instrument_fraction_sum_ += fraction;
      instrument_fraction_max_ = std::max(instrument_fraction_max_, fraction);
      ++masked_frames_;
    }
    out.emit("frames", std::move(s.frame), t);
    if (generator_->options().tof) out.emit("tof", std::move(s.tof), t);
    out.emit("groundtruth", std::move(s.groundtruth), t);
    out.emit("kinematics", std::move(s.kinematics), t);
    out.emit("points", std::move(s.points), t);
    if (s.catheter) emit_catheter(*s.catheter, t, out);
    ++index_;
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    if (masked_frames_ == 0) return;
    context().metric("instrument_fraction_mean", instrument_fraction_sum_ / static_cast<double>(masked_frames_));
    context().metric("instrument_fraction_max", instrument_fraction_max_);
  }

 private:
  double instrument_fraction_sum_ = 0.0, instrument_fraction_max_ = 0.0;
  std::size_t masked_frames_ = 0;
  void emit_catheter(const CatheterTruth& g, double t, Outputs& out) const {
    TrackedObject o;
    o.timestamp = t;
    o.name = "catheter";
    o.valid = true;
    o.frame = "world";
    o.position = g.T_world_marker.translation();
    o.velocity = g.marker_velocity;
    const Eigen::Vector3d pc = generator_->groundtruth_pose(index_).inverse() * o.position;
    if (pc.z() > 0) o.pixel = generator_->camera().project(pc);
    out.emit("catheter", std::move(o), t);
    CameraPose marker, tool;
    marker.timestamp = tool.timestamp = t;
    marker.T_world_camera = g.T_world_marker;
    tool.T_world_camera = g.T_world_surgeon_tip;
    out.emit("catheter_pose", std::move(marker), t);
    out.emit("surgeon_tool", std::move(tool), t);
  }

  std::unique_ptr<SyntheticEndoscope> generator_;
  std::uint64_t count_ = 0, index_ = 0;
  bool realtime_ = false;
  RealtimePacer pacer_;
};

}  // namespace
}  // namespace mspipe::synthetic

MSPIPE_STAGE(mspipe::synthetic::SyntheticEndoscopeStage)
