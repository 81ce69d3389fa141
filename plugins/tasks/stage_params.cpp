#include "stage_params.hpp"

#include <cmath>
#include <sstream>

#include "mspipe/io/calibration_yaml.hpp"
#include "mspipe/runtime/diagnostics.hpp"

namespace mspipe::tasks {

namespace {
constexpr double kDeg = M_PI / 180.0;

std::vector<double> base_default() {
  const Eigen::Matrix4d M = RobotSimOptions::default_base().matrix();
  std::vector<double> v;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v.push_back(M(r, c));
  return v;
}

Joints joints_from(const std::vector<double>& v) {
  // deg, deg, mm, deg
  return Joints(v[0] * kDeg, v[1] * kDeg, v[2] * 1e-3, v[3] * kDeg);
}
}  // namespace

Eigen::Isometry3d rigid_from_list(const std::vector<double>& v, const std::string& what) {
  if (v.size() != 16)
    throw ConfigError(what + ": expected 16 numbers (a 4x4 row-major matrix), got " + std::to_string(v.size()));
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = v[static_cast<std::size_t>(4 * r + c)];
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || R.determinant() < 0 ||
      !M.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)))
    throw ConfigError(what +
                      ": not a rigid transform (the rotation must be orthonormal with determinant +1, the "
                      "last row 0 0 0 1)");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = M;
  return T;
}

void add_procedure_params(StageSpec& spec) {
  spec.param(ParamSpec::path("procedure").help("procedure file (YAML, docs/tasks.md)"))
      .param(ParamSpec::texts("extra_events", {}).help("events of observers outside the tasks plugin"));
}

std::shared_ptr<const Procedure> load_procedure_param(const Params& params, StageContext& context) {
  Diagnostics diags;
  ProcedureCheckOptions options;
  options.extra_events = params.texts("extra_events");
  auto p = load_procedure(params.path("procedure"), diags, options);
  std::string errors;
  for (const auto& d : diags.sorted()) {
    if (d.severity == Diagnostic::Severity::kWarning)
      context.warn(format_diagnostic(d));
    else
      errors += "\n  " + format_diagnostic(d);
  }
  if (!p) throw ConfigError("invalid procedure " + params.path("procedure") + ":" + errors);
  return std::make_shared<const Procedure>(std::move(*p));
}

void add_robot_params(StageSpec& spec) {
  const RobotSimOptions d;
  spec.param(ParamSpec::real("dt", d.dt).range(1e-4, 1.0).unit("s").help("control step"))
      .param(ParamSpec::real("max_speed_mm_s", d.max_speed * 1e3).greater_than(0).unit("mm/s").help("tip speed bound"))
      .param(ParamSpec::reals("max_joint_speed", {35, 35, 50, 90})
                 .length(4, 4)
                 .greater_than(0)
                 .help("yaw deg/s, pitch deg/s, insertion mm/s, roll deg/s"))
      .param(ParamSpec::reals("joint_lower", {-70, -50, 20, -175})
                 .length(4, 4)
                 .help("yaw, pitch deg, insertion mm, roll deg"))
      .param(ParamSpec::reals("joint_upper", {70, 50, 240, 175})
                 .length(4, 4)
                 .help("yaw, pitch deg, insertion mm, roll deg"))
      .param(
          ParamSpec::reals("initial_joints", {0, 0, 60, 0}).length(4, 4).help("yaw, pitch deg, insertion mm, roll deg"))
      .param(ParamSpec::real("initial_gripper", d.initial_gripper).range(0, 1).help("opening, 0 closed .. 1 open"))
      .param(ParamSpec::real("position_noise_mm", d.position_noise * 1e3)
                 .range(0, 50)
                 .unit("mm")
                 .help("3-D RMS settling error per waypoint (the da Vinci's ~1 mm)"))
      .param(ParamSpec::integer("seed", static_cast<std::int64_t>(d.seed)).min(0).help("of the positioning error"))
      .param(ParamSpec::real("gripper_time_s", d.gripper_time).greater_than(0).unit("s").help("open to closed"))
      .param(ParamSpec::real("clearance_mm", d.clearance * 1e3)
                 .min(0)
                 .unit("mm")
                 .help("to structures other than the target's"))
      .param(ParamSpec::flag("check_shaft", d.check_shaft).help("check the shaft at each waypoint too"))
      .param(ParamSpec::flag("stop_on_collision", d.stop_on_collision).help("refuse paths that violate the clearance"))
      .param(ParamSpec::reals("base_in_world", base_default())
                 .length(16, 16)
                 .help("T_world_base, 4x4 row-major, metres (base origin = RCM, +z = shaft at zero joints)"))
      .param(ParamSpec::reals("hand_eye", {}).help("T_tool_camera, 4x4 row-major, metres: report the camera pose"))
      .param(ParamSpec::path("calibration").optional().help("calibration YAML with the frames (overrides the lists)"))
      .param(ParamSpec::text("base_key", "base_world")
                 .help("calibration key of T_base_world (inverted), or of T_world_base if it is named world_base"))
      .param(ParamSpec::text("hand_eye_key", "").help("calibration key of T_tool_camera; empty: none"));
}

RobotSimOptions robot_options(const Params& p, const std::string& node) {
  RobotSimOptions o;
  o.dt = p.real("dt");
  o.max_speed = p.real("max_speed_mm_s") * 1e-3;
  o.max_joint_speed = joints_from(p.reals("max_joint_speed"));
  o.limits.lower = joints_from(p.reals("joint_lower"));
  o.limits.upper = joints_from(p.reals("joint_upper"));
  o.initial_joints = joints_from(p.reals("initial_joints"));
  o.initial_gripper = p.real("initial_gripper");
  o.position_noise = p.real("position_noise_mm") * 1e-3;
  o.seed = static_cast<std::uint64_t>(p.integer("seed"));
  o.gripper_time = p.real("gripper_time_s");
  o.clearance = p.real("clearance_mm") * 1e-3;
  o.check_shaft = p.flag("check_shaft");
  o.stop_on_collision = p.flag("stop_on_collision");
  o.T_world_base = rigid_from_list(p.reals("base_in_world"), node + ": base_in_world");
  if (!p.reals("hand_eye").empty()) o.T_tool_camera = rigid_from_list(p.reals("hand_eye"), node + ": hand_eye");
  if (p.has("calibration")) {
    const Calibration c = read_calibration_file(p.path("calibration"));
    std::string keys;
    for (const auto& [k, T] : c.transforms) keys += (keys.empty() ? "" : ", ") + k;
    const std::string base_key = p.text("base_key");
    const auto b = c.transforms.find(base_key);
    if (b == c.transforms.end())
      throw ConfigError(node + ": calibration " + p.path("calibration") + " has no transform '" + base_key +
                        "' (base_key); it has: " + (keys.empty() ? "none" : keys));
    o.T_world_base = base_key == "world_base" ? b->second : b->second.inverse();
    const std::string he = p.text("hand_eye_key");
    if (!he.empty()) {
      const auto h = c.transforms.find(he);
      if (h == c.transforms.end())
        throw ConfigError(node + ": calibration " + p.path("calibration") + " has no transform '" + he +
                          "' (hand_eye_key); it has: " + (keys.empty() ? "none" : keys));
      o.T_tool_camera = h->second;
    }
  }
  if (auto problem = o.validate(); !problem.empty()) throw ConfigError(node + ": " + problem);
  return o;
}

void add_tool_observer_params(StageSpec& spec) {
  spec.param(ParamSpec::real("tool_tolerance_mm", ToolObserverOptions().tolerance * 1e3)
                 .greater_than(0)
                 .unit("mm")
                 .help("tool_at_target: tip within this distance of the goal"));
}

ToolObserverOptions tool_observer_options(const Params& p, const std::string& node) {
  ToolObserverOptions o;
  o.tolerance = p.real("tool_tolerance_mm") * 1e-3;
  if (auto problem = o.validate(); !problem.empty()) throw ConfigError(node + ": " + problem);
  return o;
}

void add_object_observer_params(StageSpec& spec) {
  const ObjectObserverOptions d;
  spec.param(ParamSpec::integer("recognise_frames", d.recognise_frames)
                 .min(1)
                 .help("valid samples before object_recognised"))
      .param(ParamSpec::integer("lost_frames", d.lost_frames).min(1).help("invalid samples before object_lost"))
      .param(ParamSpec::real("lift_mm", d.lift * 1e3).greater_than(0).unit("mm").help("rise that makes object_lifted"))
      .param(ParamSpec::real("rest_speed_mm_s", d.rest_speed * 1e3).greater_than(0).unit("mm/s").help("below: at rest"))
      .param(
          ParamSpec::real("rest_time_s", d.rest_time).min(0).unit("s").help("at rest this long re-arms object_lifted"))
      .param(ParamSpec::real("grasp_reach_mm", d.grasp_reach * 1e3)
                 .greater_than(0)
                 .unit("mm")
                 .help("object_at_tool distance"))
      .param(ParamSpec::reals("up", {0, 0, 1}).length(3, 3).help("the world's vertical"));
}

ObjectObserverOptions object_observer_options(const Params& p, const std::string& node) {
  ObjectObserverOptions o;
  o.recognise_frames = static_cast<int>(p.integer("recognise_frames"));
  o.lost_frames = static_cast<int>(p.integer("lost_frames"));
  o.lift = p.real("lift_mm") * 1e-3;
  o.rest_speed = p.real("rest_speed_mm_s") * 1e-3;
  o.rest_time = p.real("rest_time_s");
  o.grasp_reach = p.real("grasp_reach_mm") * 1e-3;
  const auto& u = p.reals("up");
  o.up = Eigen::Vector3d(u[0], u[1], u[2]);
  if (auto problem = o.validate(); !problem.empty()) throw ConfigError(node + ": " + problem);
  o.up.normalize();
  return o;
}

}  // namespace mspipe::tasks
