// tasks.closed_loop: supervisor + dispatcher + robot.sim + tool observer in
// one loop (stage adapter over task_loop.hpp). Pipelines are acyclic, so the
// supervisor-robot loop is closed inside this stage; perception comes in.
#include <cmath>
#include <memory>
#include <optional>
#include <sstream>

#include "mspipe/artifact.hpp"
#include "mspipe/payloads/mesh.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/payloads/task.hpp"
#include "mspipe/payloads/tracked_object.hpp"
#include "mspipe/plugin.hpp"
#include "report.hpp"
#include "stage_params.hpp"
#include "task_loop.hpp"

namespace mspipe::tasks {
namespace {

class ClosedLoopStage : public Stage {
 public:
  static StageSpec spec() {
    StageSpec s("tasks.closed_loop", "A procedure executed on the simulated RCM arm, driven by perception");
    s.description(
         "Every robot step (dt): the arm moves, the tool observer reports tool_at_target / target_not_reachable / "
         "collision_warning / gripper_open|closed, the supervisor fires transitions, the dispatcher re-commands "
         "the arm. Each input tick first simulates the arm up to the tick's time, then applies its targets, object "
         "(observed: object_recognised / lost / lifted / at_tool) and events. After the inputs end (or with no "
         "streaming input at all) the loop runs on until the procedure ends or timeout_s. With simulate_grasp a "
         "closed gripper holds the object within grasp reach and carries it. Metrics: outcome, duration_s, "
         "transitions, resets, final_state, entered.<state>_s, time_to_target_s, reached.<state>.error_mm (tip "
         "to commanded goal) and .target_error_mm (tip to the goal from the ground-truth targets), final_error_mm, "
         "final_target_error_mm, steps, path_length_mm, max_speed_mm_s, refusals, collision_warnings, "
         "min_clearance_mm; with a grasp grasps, grasp_time_s, grasp_offset_mm and, given object_truth, grasp_error_mm "
         "and "
         "grasp_tracking_error_mm. Artifacts: transitions_file, tool_path.csv, commands.csv, reaches.csv.")
        .input<TaskEvents>("events", "perception and surgeon events", kPortOptional)
        .input<TargetPoints>("targets", "named targets (world), e.g. from tasks.targets", kPortOptional)
        .input<TrackedObject>("object", "a tracked object (world)", kPortOptional)
        .input<TrackedObject>("object_truth", "the object's true position (world), for the grasp errors", kPortOptional)
        .input<TriangleMesh>("model", "registered model (world) for the clearance check", kPortLatched | kPortOptional)
        .input<TargetPoints>("groundtruth", "true target positions, for the target errors",
                             kPortLatched | kPortOptional)
        .output<SurgemeCommand>("commands", "every new or updated command")
        .output<RobotState>("robot", "the arm's state every state_every steps")
        .output<CameraPose>("tool_pose", "the tool tip's pose (as T_world_camera) in pose_frame")
        .output<CameraPose>("camera_pose", "T_world_camera through hand_eye, when set")
        .output<TaskEvents>("events", "every event the supervisor received, one item per input tick");
    add_procedure_params(s);
    add_robot_params(s);
    add_tool_observer_params(s);
    add_object_observer_params(s);
    add_report_params(s);
    s.param(ParamSpec::flag("simulate_grasp", true).help("a closed gripper near the object carries it"))
        .param(ParamSpec::real("timeout_s", 300).greater_than(0).unit("s").help("run time after the start"))
        .param(ParamSpec::integer("state_every", 1).min(1).help("emit every n-th robot state"))
        .param(ParamSpec::text("pose_frame", "world").one_of({"world", "base"}).help("frame of tool_pose"))
        .param(ParamSpec::real("max_final_error_mm")
                   .optional()
                   .min(0)
                   .unit("mm")
                   .help("quality gate on final_target_error_mm (else final_error_mm)"))
        .param(ParamSpec::real("max_grasp_error_mm")
                   .optional()
                   .min(0)
                   .unit("mm")
                   .help("quality gate on grasp_error_mm (needs object_truth)"));
    return s;
  }

  void configure(const Params& p) override {
    const std::string& node = context().node_name();
    procedure_ = load_procedure_param(p, context());
    TaskLoopOptions o;
    o.robot = robot_options(p, node);
    o.tool = tool_observer_options(p, node);
    o.object = object_observer_options(p, node);
    o.simulate_grasp = p.flag("simulate_grasp");
    o.timeout = p.real("timeout_s");
    if (auto problem = o.validate(); !problem.empty()) throw ConfigError(node + ": " + problem);
    loop_.emplace(procedure_, o);
    expect_ = p.text("expect_outcome");
    target_state_ = p.text("target_state");
    csv_ = p.text("transitions_file");
    every_ = static_cast<std::size_t>(p.integer("state_every"));
    base_frame_ = p.text("pose_frame") == "base";
    if (p.has("max_final_error_mm")) max_final_error_ = p.real("max_final_error_mm");
    if (p.has("max_grasp_error_mm")) max_grasp_error_ = p.real("max_grasp_error_mm");
    has_camera_ = o.robot.T_tool_camera.has_value();
    path_ << "time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,insertion_mm,roll_deg,gripper,speed_mm_s,sequence,holding\n";
    commands_ << "time_s,sequence,state,surgeme,target,waypoints,goal_x_mm,goal_y_mm,goal_z_mm,finished,outcome\n";
    path_.precision(6);
    commands_.precision(6);
    path_ << std::fixed;
    commands_ << std::fixed;
  }

  Flow process(const Inputs& in, Outputs& out) override {
    if (!configured_inputs_) {
      configured_inputs_ = true;
      if (auto mesh = in.get<TriangleMesh>("model"))
        loop_->set_obstacles(std::make_shared<const CollisionModel>(CollisionModel::from_mesh(*mesh)));
      if (auto gt = in.get<TargetPoints>("groundtruth")) loop_->set_groundtruth(*gt);
    }
    const auto events = in.get<TaskEvents>("events");
    const auto targets = in.get<TargetPoints>("targets");
    const auto object = in.get<TrackedObject>("object");
    if (auto truth = in.get<TrackedObject>("object_truth"); truth && truth->valid) {
      if (truth->frame != "world")
        throw DataError("input 'object_truth'",
                        "object '" + truth->name + "' is in frame '" + truth->frame + "', expected 'world'");
      loop_->set_object_truth(truth->position);
    }
    double t = std::nan("");
    for (const char* port : {"events", "targets", "object"})
      if (std::isnan(t) && in.connected(port)) t = in.timestamp(port);
    if (std::isnan(t)) t = events ? events->timestamp : targets ? targets->timestamp : object ? object->timestamp : 0.0;
    if (!events && !targets && !object) {
      // Only latched inputs (or none): a run without perception.
      loop_->input(t, {});
      loop_->run_out();
    } else {
      loop_->input(t, events ? events->events : std::vector<TaskEvent>{}, targets.get(), object.get());
    }
    flush(out, t);
    return Flow::kContinue;
  }

  void finish(Outputs& out) override {
    loop_->run_out();
    flush(out, loop_->robot().time());
    auto& ctx = context();
    const Supervisor& s = loop_->supervisor();
    const std::string outcome = loop_->outcome();
    if (loop_->timed_out()) ctx.warn("timeout: the procedure did not end within timeout_s");
    report_procedure(s, outcome, ctx, target_state_, csv_);
    const TaskLoopStats& st = loop_->stats();
    ctx.metric("steps", static_cast<double>(st.steps));
    ctx.metric("path_length_mm", st.path_length * 1e3);
    ctx.metric("max_speed_mm_s", st.max_speed * 1e3);
    ctx.metric("refusals", static_cast<double>(st.refusals));
    ctx.metric("collision_warnings", static_cast<double>(st.collision_warnings));
    if (std::isfinite(st.min_clearance)) ctx.metric("min_clearance_mm", st.min_clearance * 1e3);
    std::ostringstream reaches;
    reaches.precision(6);
    reaches << std::fixed << "time_s,state,target,tip_x_mm,tip_y_mm,tip_z_mm,error_mm,target_error_mm\n";
    for (const ReachRecord& r : loop_->reaches()) {
      ctx.metric("reached." + r.state + ".error_mm", r.error * 1e3);
      if (!std::isnan(r.groundtruth_error))
        ctx.metric("reached." + r.state + ".target_error_mm", r.groundtruth_error * 1e3);
      reaches << r.time << ',' << r.state << ',' << r.target << ',' << r.tip.x() * 1e3 << ',' << r.tip.y() * 1e3 << ','
              << r.tip.z() * 1e3 << ',' << r.error * 1e3 << ',' << r.groundtruth_error * 1e3 << '\n';
    }
    report_grasps(ctx);
    std::optional<double> final_error;
    if (!loop_->reaches().empty()) {
      const ReachRecord& last = loop_->reaches().back();
      ctx.metric("final_error_mm", last.error * 1e3);
      final_error = last.error * 1e3;
      if (!std::isnan(last.groundtruth_error)) {
        ctx.metric("final_target_error_mm", last.groundtruth_error * 1e3);
        final_error = last.groundtruth_error * 1e3;
      }
    }
    write_file_atomically(ctx.artifact_path("tool_path.csv"), path_.str());
    write_file_atomically(ctx.artifact_path("commands.csv"), commands_.str());
    write_file_atomically(ctx.artifact_path("reaches.csv"), reaches.str());
    gate_outcome(ctx, expect_, outcome);
    if (max_grasp_error_) {
      const auto& g = loop_->grasps();
      if (g.empty() || !g.front().has_truth)
        ctx.fail_quality_gate("no grasp with a ground truth (object_truth) to check max_grasp_error_mm against");
      else if (const double e = (g.front().tip - g.front().truth).norm() * 1e3; e > *max_grasp_error_)
        ctx.fail_quality_gate("grasp error " + std::to_string(e) +
                              " mm above max_grasp_error_mm = " + std::to_string(*max_grasp_error_));
    }
    if (max_final_error_) {
      if (!final_error)
        ctx.fail_quality_gate("no motion was completed, so there is no final error to check");
      else if (*final_error > *max_final_error_)
        ctx.fail_quality_gate("final error " + std::to_string(*final_error) +
                              " mm above max_final_error_mm = " + std::to_string(*max_final_error_));
    }
  }

 private:
  // The first grasp: grasp_time_s (from the start), grasp_offset_mm (tip to the tracked object), and with
  // object_truth grasp_error_mm (tip to the true object) and grasp_tracking_error_mm (tracked to true).
  void report_grasps(StageContext& ctx) const {
    const auto& grasps = loop_->grasps();
    ctx.metric("grasps", static_cast<double>(grasps.size()));
    if (grasps.empty()) return;
    const GraspRecord& g = grasps.front();
    ctx.metric("grasp_time_s", g.time - loop_->supervisor().start_time());
    ctx.metric("grasp_offset_mm", (g.tip - g.observed).norm() * 1e3);
    if (!g.has_truth) return;
    ctx.metric("grasp_error_mm", (g.tip - g.truth).norm() * 1e3);
    ctx.metric("grasp_tracking_error_mm", (g.observed - g.truth).norm() * 1e3);
  }

  void flush(Outputs& out, double t) {
    const double kDeg = 180.0 / M_PI;
    for (const RobotState& s : loop_->take_states()) {
      const Eigen::Vector3d p = s.T_world_tool.translation() * 1e3;
      path_ << s.timestamp << ',' << p.x() << ',' << p.y() << ',' << p.z() << ',' << s.joints[0] * kDeg << ','
            << s.joints[1] * kDeg << ',' << s.joints[2] * 1e3 << ',' << s.joints[3] * kDeg << ',' << s.gripper << ','
            << s.speed * 1e3 << ',' << s.command_sequence << ',' << s.holding << '\n';
      if (count_++ % every_ != 0) continue;
      out.emit("robot", s, s.timestamp);
      CameraPose pose;
      pose.timestamp = s.timestamp;
      pose.T_world_camera = base_frame_ ? s.T_base_tool : s.T_world_tool;
      out.emit("tool_pose", pose, s.timestamp);
      if (has_camera_) {
        CameraPose cam;
        cam.timestamp = s.timestamp;
        cam.T_world_camera = s.T_world_tool * *loop_->robot().options().T_tool_camera;
        out.emit("camera_pose", cam, s.timestamp);
      }
    }
    for (const SurgemeCommand& c : loop_->take_commands()) {
      const Eigen::Vector3d g = c.waypoints.empty() ? Eigen::Vector3d::Constant(std::nan("")) : c.waypoints.back();
      commands_ << c.timestamp << ',' << c.sequence << ',' << c.state << ',' << c.surgeme << ',' << c.target << ','
                << c.waypoints.size() << ',' << g.x() * 1e3 << ',' << g.y() * 1e3 << ',' << g.z() * 1e3 << ','
                << (c.finished ? 1 : 0) << ',' << c.outcome << '\n';
      out.emit("commands", c, c.timestamp);
    }
    TaskEvents e;
    e.timestamp = t;
    e.events = loop_->take_events();
    out.emit("events", std::move(e), t);
  }

  std::shared_ptr<const Procedure> procedure_;
  std::optional<TaskLoop> loop_;
  bool configured_inputs_ = false;
  bool has_camera_ = false, base_frame_ = false;
  std::string expect_, target_state_, csv_;
  std::optional<double> max_final_error_, max_grasp_error_;
  std::size_t every_ = 1, count_ = 0;
  std::ostringstream path_, commands_;
};

}  // namespace
}  // namespace mspipe::tasks

MSPIPE_STAGE(mspipe::tasks::ClosedLoopStage)
