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
    const SyntheticEndoscopeOptions d;  // the defaults of the realistic effects (one source)
    const InterruptionOptions di;       // the interruption defaults
    return StageSpec(
               "sensors.synthetic_endoscope",
               "Deterministic synthetic laparoscopic scene (RCM endoscope, breathing, instruments) with ground truth")
        .description(
            "Renders a textured pelvic cavity carrying the Table 7.1 labels from an endoscope pivoting about a "
            "remote centre of motion. Ground truth comes from the generator's own geometry. The `tof` frame holds "
            "only depth; its T_left_right is the ToF camera's pose in the colour camera's frame. By default the "
            "scene is realistic (real tissue texture, tip light, camera effects, depth and kinematic noise, "
            "realistic instruments; docs/synthetic_scene.md); `realism: ideal` gives the former ideal scene "
            "byte for byte.")
        .output<Frame>("frames", "BGR image (+right when stereo), depth (m), labels (Table 7.1 ids), instrument mask")
        .output<Frame>("depth_truth",
                       "the exact depth (m) of `frames`' pixels, for evaluation: `frames`' depth is the noisy "
                       "RGB-D measurement when depth_noise is on")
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
        .param(ParamSpec::flag("realtime", false).help("pace frames at rate_hz instead of as fast as possible"))
        .param(ParamSpec::text("interruption", "none")
                   .one_of({"none", "withdrawal", "blackout", "smoke", "occlusion", "dropped_frames", "low_rate",
                            "elsewhere"})
                   .help("the view interrupted over [interruption_start_s, interruption_end_s): the endoscope "
                         "withdrawn along its port and reinserted, a lens blackout, smoke, an instrument right in "
                         "front of the lens, frames dropped, the frame rate cut to low_rate_hz, or the lens blind "
                         "while the shaft is re-aimed by reaim_deg (back elsewhere, held reaim_hold_s, then turned "
                         "back in view over reaim_back_s); ground truth and kinematics go on"))
        .param(ParamSpec::real("interruption_start_s", di.start_s).min(0).unit("s").help("when the view is lost"))
        .param(ParamSpec::real("interruption_end_s", di.end_s).min(0).unit("s").help("when the view is back"))
        .param(ParamSpec::real("withdrawal_m", di.withdrawal_m)
                   .greater_than(0)
                   .max(0.3)
                   .unit("m")
                   .help("withdrawal: how far the shaft is pulled back (beyond the insertion: out of the body)"))
        .param(ParamSpec::real("smoke_density", di.smoke_density)
                   .greater_than(0)
                   .max(1)
                   .help("smoke: share of the image the haze replaces at its thickest"))
        .param(ParamSpec::real("occlusion_fraction", di.occlusion_fraction)
                   .greater_than(0)
                   .max(1)
                   .help("occlusion: share of the view the instrument in front of the lens covers"))
        .param(ParamSpec::real("reaim_deg", di.reaim_deg)
                   .greater_than(0)
                   .max(60)
                   .unit("deg")
                   .help("elsewhere: how much further the shaft tilts about the RCM"))
        .param(ParamSpec::real("reaim_hold_s", di.reaim_hold_s)
                   .greater_than(0)
                   .unit("s")
                   .help("elsewhere: how long the view stays at the new place"))
        .param(ParamSpec::real("reaim_back_s", di.reaim_back_s)
                   .greater_than(0)
                   .unit("s")
                   .help("elsewhere: how long the turn back to the path takes (in view)"))
        .param(ParamSpec::real("low_rate_hz", di.low_rate_hz)
                   .greater_than(0)
                   .max(1000)
                   .unit("Hz")
                   .help("low_rate: the frame rate during the interruption"))
        .param(ParamSpec::text("realism", d.realism == Realism::kIdeal ? "ideal" : "realistic")
                   .one_of({"realistic", "ideal"})
                   .help("ideal: the scene before the realistic effects, byte for byte (every effect below off)"))
        .param(ParamSpec::flag("real_texture", d.real_texture.enabled)
                   .help("tissue textured from real frames (tools masked out); procedural when none is found"))
        .param(ParamSpec::text("tissue_textures", d.real_texture.source)
                   .help("a list file (an image path a line), a folder of images, or auto: the train-split "
                         "frames of texture_candidates.txt in $MSPIPE_DATA[/surgical_images] or "
                         "shared/data/surgical_images above the working directory"))
        .param(ParamSpec::integer("tissue_texture_frames", d.real_texture.max_images)
                   .range(1, 256)
                   .help("real frames quilted into the tissue texture"))
        .param(ParamSpec::real("organ_tint", d.real_texture.organ_tint)
                   .range(0, 1)
                   .help("how much of each organ's base colour the real texture takes (0: real colours)"))
        .param(ParamSpec::flag("tip_light", d.shading.enabled)
                   .help("per-pixel light at the endoscope's tip: highlights move with it; false: ideal shading"))
        .param(ParamSpec::reals("light_offset_m", {d.shading.light_offset_m.x(), d.shading.light_offset_m.y(),
                                                   d.shading.light_offset_m.z()})
                   .length(3, 3)
                   .range(-0.02, 0.02)
                   .unit("m")
                   .help("the light's position in the camera frame (x right, y down)"))
        .param(ParamSpec::flag("shadows", d.shading.shadows).help("shadows cast by the tip light"))
        .param(ParamSpec::real("tissue_specular", d.shading.tissue_specular)
                   .range(0, 2)
                   .help("highlight strength of wet tissue"))
        .param(ParamSpec::real("tissue_shininess", d.shading.tissue_shininess)
                   .range(1, 1000)
                   .help("Blinn-Phong exponent of wet tissue (higher: smaller highlights)"))
        .param(ParamSpec::real("tissue_relief", d.shading.relief)
                   .range(0, 5)
                   .help("micro-relief breaking highlights into spots (0: smooth tissue)"))
        .param(ParamSpec::flag("sensor_noise", d.camera_effects.noise).help("photon shot and read noise"))
        .param(ParamSpec::real("read_noise_dn", d.camera_effects.read_noise_dn)
                   .range(0, 50)
                   .help("std of the read noise, 8-bit levels"))
        .param(ParamSpec::real("shot_noise_gain", d.camera_effects.shot_noise_gain)
                   .range(0, 10)
                   .help("shot noise variance per 8-bit level"))
        .param(ParamSpec::flag("motion_blur", d.camera_effects.motion_blur)
                   .help("blur by the camera's motion over the shutter time"))
        .param(ParamSpec::real("exposure_time_s", d.camera_effects.exposure_s)
                   .range(0, 0.2)
                   .unit("s")
                   .help("shutter time (motion blur length)"))
        .param(ParamSpec::flag("vignetting", d.camera_effects.vignetting).help("darker image corners"))
        .param(ParamSpec::real("vignetting_strength", d.camera_effects.vignetting_strength)
                   .range(0, 0.95)
                   .help("fraction of the brightness lost in the corners"))
        .param(ParamSpec::flag("lens_distortion", d.camera_effects.distortion)
                   .help("radial-tangential lens distortion; `frames`' camera models carry it"))
        .param(ParamSpec::reals("distortion_coefficients", d.camera_effects.distortion_coefficients)
                   .length(5, 5)
                   .range(-1, 1)
                   .help("OpenCV's k1 k2 p1 p2 k3"))
        .param(ParamSpec::flag("auto_exposure", d.camera_effects.auto_exposure)
                   .help("gain following the image's brightness (instruments and close tissue darken the rest)"))
        .param(ParamSpec::real("exposure_target", d.camera_effects.exposure_target)
                   .range(10, 240)
                   .help("mean grey level the auto-exposure aims at"))
        .param(ParamSpec::real("exposure_strength", d.camera_effects.exposure_strength)
                   .range(0, 1)
                   .help("0: fixed gain, 1: the target met exactly"))
        .param(ParamSpec::real("exposure_hunting", d.camera_effects.exposure_hunting)
                   .range(0, 0.5)
                   .help("relative amplitude of the auto-exposure's slow oscillation"))
        .param(ParamSpec::flag("depth_noise", d.depth_noise.enabled)
                   .help("RGB-D (`frames`' depth) and ToF measurement noise: grows with depth, edge dropouts, "
                         "holes on highlights; depth_truth stays exact"))
        .param(ParamSpec::real("depth_noise_std_m", d.depth_noise.rgbd.std_at_reference_m)
                   .range(0, 0.05)
                   .unit("m")
                   .help("RGB-D depth std at depth_noise_reference_m (grows with depth squared; the ToF's "
                         "is tof_noise_std_m there, growing linearly)"))
        .param(ParamSpec::real("depth_noise_reference_m", d.depth_noise.rgbd.reference_depth_m)
                   .range(0.01, 1)
                   .unit("m")
                   .help("depth at which the depth noise std is given"))
        .param(ParamSpec::real("depth_edge_dropout", d.depth_noise.rgbd.edge_dropout)
                   .range(0, 1)
                   .help("probability that a pixel on a depth edge has no depth"))
        .param(ParamSpec::real("depth_hole_fraction", d.depth_noise.rgbd.hole_fraction)
                   .range(0, 0.5)
                   .help("fraction of other pixels without depth"))
        .param(ParamSpec::flag("kinematic_bias", d.kinematic_bias.enabled)
                   .help("a slowly drifting bias on `kinematics`, which then publishes the nominal covariance"))
        .param(ParamSpec::real("kinematic_bias_translation_std_m", d.kinematic_bias.translation_std_m)
                   .range(0, 0.1)
                   .unit("m")
                   .help("per-axis std of the drifting bias"))
        .param(ParamSpec::real("kinematic_bias_rotation_std_deg", d.kinematic_bias.rotation_std_deg)
                   .range(0, 20)
                   .unit("deg")
                   .help("per-axis std of the drifting rotation bias"))
        .param(ParamSpec::real("kinematic_bias_time_s", d.kinematic_bias.time_constant_s)
                   .range(0.5, 1e5)
                   .unit("s")
                   .help("correlation time of the bias"))
        .param(ParamSpec::real("kinematic_nominal_translation_std_m", d.kinematic_bias.nominal_translation_std_m)
                   .range(0, 0.1)
                   .unit("m")
                   .help("per-axis translation std published in the covariance (what SLAM is told)"))
        .param(ParamSpec::real("kinematic_nominal_rotation_std_deg", d.kinematic_bias.nominal_rotation_std_deg)
                   .range(0, 20)
                   .unit("deg")
                   .help("per-axis rotation std published in the covariance"))
        .param(ParamSpec::flag("realistic_instruments", d.realistic_tools.enabled)
                   .help("black and grey shafts with markings and text, metal jaws; tips moving towards and away "
                         "from the camera; odd instruments enter from their trocar"))
        .param(ParamSpec::real("instrument_depth_amplitude_m", d.realistic_tools.depth_amplitude_m)
                   .range(0, 0.05)
                   .unit("m")
                   .help("in-and-out motion of the tips along their shafts"))
        .param(ParamSpec::real("instrument_lift_amplitude_m", d.realistic_tools.height_amplitude_m)
                   .range(0, 0.05)
                   .unit("m")
                   .help("tips rising towards the camera and back"))
        .param(ParamSpec::real("instrument_entry_s", d.realistic_tools.entry_duration_s)
                   .greater_than(0)
                   .unit("s")
                   .help("time an entering instrument takes to slide into the view"));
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
      if (auto problem = o.catheter.validate(); !problem.empty()) throw ConfigError(problem);
    InterruptionOptions& io = o.interruption;
    parse_interruption_kind(p.text("interruption"), &io.kind);  // one_of checked the name
    io.start_s = p.real("interruption_start_s");
    io.end_s = p.real("interruption_end_s");
    io.withdrawal_m = p.real("withdrawal_m");
    io.smoke_density = p.real("smoke_density");
    io.occlusion_fraction = p.real("occlusion_fraction");
    io.low_rate_hz = p.real("low_rate_hz");
    io.reaim_deg = p.real("reaim_deg");
    io.reaim_hold_s = p.real("reaim_hold_s");
    io.reaim_back_s = p.real("reaim_back_s");
    if (io.kind != InterruptionKind::kNone)
      if (const std::string problem = io.validate(); !problem.empty()) throw ConfigError(problem);
    o.realism = p.text("realism") == "ideal" ? Realism::kIdeal : Realism::kRealistic;
    o.real_texture.enabled = p.flag("real_texture");
    o.real_texture.source = p.text("tissue_textures");
    o.real_texture.max_images = static_cast<int>(p.integer("tissue_texture_frames"));
    o.real_texture.organ_tint = p.real("organ_tint");
    o.shading.enabled = p.flag("tip_light");
    const std::vector<double>& lo = p.reals("light_offset_m");
    o.shading.light_offset_m = Eigen::Vector3d(lo[0], lo[1], lo[2]);
    o.shading.shadows = p.flag("shadows");
    o.shading.tissue_specular = p.real("tissue_specular");
    o.shading.tissue_shininess = p.real("tissue_shininess");
    o.shading.relief = p.real("tissue_relief");
    CameraEffectsOptions& c = o.camera_effects;
    c.noise = p.flag("sensor_noise");
    c.read_noise_dn = p.real("read_noise_dn");
    c.shot_noise_gain = p.real("shot_noise_gain");
    c.motion_blur = p.flag("motion_blur");
    c.exposure_s = p.real("exposure_time_s");
    c.vignetting = p.flag("vignetting");
    c.vignetting_strength = p.real("vignetting_strength");
    c.distortion = p.flag("lens_distortion");
    c.distortion_coefficients = p.reals("distortion_coefficients");
    c.auto_exposure = p.flag("auto_exposure");
    c.exposure_target = p.real("exposure_target");
    c.exposure_strength = p.real("exposure_strength");
    c.exposure_hunting = p.real("exposure_hunting");
    o.depth_noise.enabled = p.flag("depth_noise");
    o.depth_noise.rgbd.std_at_reference_m = p.real("depth_noise_std_m");
    o.depth_noise.rgbd.reference_depth_m = o.depth_noise.tof.reference_depth_m = p.real("depth_noise_reference_m");
    o.depth_noise.rgbd.edge_dropout = p.real("depth_edge_dropout");
    o.depth_noise.rgbd.hole_fraction = p.real("depth_hole_fraction");
    KinematicBiasOptions& kb = o.kinematic_bias;
    kb.enabled = p.flag("kinematic_bias");
    kb.translation_std_m = p.real("kinematic_bias_translation_std_m");
    kb.rotation_std_deg = p.real("kinematic_bias_rotation_std_deg");
    kb.time_constant_s = p.real("kinematic_bias_time_s");
    kb.nominal_translation_std_m = p.real("kinematic_nominal_translation_std_m");
    kb.nominal_rotation_std_deg = p.real("kinematic_nominal_rotation_std_deg");
    o.realistic_tools.enabled = p.flag("realistic_instruments");
    o.realistic_tools.depth_amplitude_m = p.real("instrument_depth_amplitude_m");
    o.realistic_tools.height_amplitude_m = p.real("instrument_lift_amplitude_m");
    o.realistic_tools.entry_duration_s = p.real("instrument_entry_s");
    generator_ = std::make_unique<SyntheticEndoscope>(o);
    // Never silent about the texture: which frames, or why the procedural one.
    context().metric("tissue_texture", generator_->texture_source());
    if (o.realism == Realism::kRealistic && o.real_texture.enabled && !generator_->real_texture())
      context().warn("tissue texture: " + generator_->texture_source());
    else
      context().info("tissue texture: " + generator_->texture_source());
    count_ = static_cast<std::uint64_t>(p.integer("frames"));
    realtime_ = p.flag("realtime");
    std::uint64_t delivered = 0;
    for (std::uint64_t i = 0; i < count_; ++i) delivered += generator_->delivered(i) ? 1 : 0;
    context().expect_items(delivered);
    if (io.kind != InterruptionKind::kNone) {
      context().metric("interruption", std::string(to_string(io.kind)));
      context().metric("interruption_start_s", io.start_s);
      context().metric("interruption_end_s", io.end_s);
      context().metric("frames_delivered", static_cast<double>(delivered));
    }
  }

  Flow process(const Inputs&, Outputs& out) override {
    while (index_ < count_ && !generator_->delivered(index_)) ++index_;  // dropped frames, a low rate
    if (index_ >= count_ || context().stop_requested()) return Flow::kEndOfStream;
    if (realtime_) pacer_.wait_until_due(generator_->timestamp(index_));
    SyntheticSample s = generator_->render(index_);
    const double t = s.frame.timestamp;
    if (!mesh_emitted_) out.emit("mesh", std::make_shared<const TriangleMesh>(generator_->preoperative_mesh()), t);
    mesh_emitted_ = true;
    // How much of the view the instruments cover (the 10-40 %), from the generator's own mask.
    if (!s.frame.mask.empty()) {
      const double fraction =
          static_cast<double>(cv::countNonZero(s.frame.mask)) / static_cast<double>(s.frame.mask.total());
      instrument_fraction_sum_ += fraction;
      instrument_fraction_max_ = std::max(instrument_fraction_max_, fraction);
      ++masked_frames_;
    }
    Frame truth;
    truth.timestamp = t;
    truth.index = s.frame.index;
    truth.source = "synthetic_endoscope/depth_truth";
    truth.camera = s.frame.camera;
    truth.depth = s.depth_truth;
    out.emit("frames", std::move(s.frame), t);
    out.emit("depth_truth", std::move(truth), t);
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
  bool mesh_emitted_ = false;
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
    if (pc.z() > 0) o.pixel = project_distorted(generator_->camera(), pc);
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
