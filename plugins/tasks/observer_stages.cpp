// The observers as stages (adapters over observers.hpp), the event merger and
// the camera-to-world conversion of tracked objects. Every observer emits one
// TaskEvents per input item (empty when nothing changed) so that observers of
// one source stay zipped downstream.
#include <cmath>
#include <optional>

#include "mspipe/payloads/metrics.hpp"
#include "mspipe/payloads/point_cloud.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/payloads/task.hpp"
#include "mspipe/payloads/tracked_object.hpp"
#include "mspipe/payloads/transform.hpp"
#include "mspipe/plugin.hpp"
#include "object_adapter.hpp"
#include "observers.hpp"
#include "registration_checks.hpp"
#include "stage_params.hpp"

namespace mspipe::tasks {
namespace {

double stamp(const Inputs& in, const char* port, double fallback) {
  const double t = in.timestamp(port);
  return std::isnan(t) ? fallback : t;
}

// The shape every observer stage shares: an observer (observers.hpp) made in
// configure(), and one TaskEvents per input item, stamped with the item's time
// and each event tagged with the node that saw it.
template <class Observer>
class ObserverStage : public Stage {
 protected:
  void emit_events(Outputs& out, std::vector<TaskEvent> events, double t) {
    TaskEvents item;
    item.timestamp = t;
    for (auto& e : events) e.source = context().node_name();
    item.events = std::move(events);
    out.emit("events", std::move(item), t);
  }
  std::optional<Observer> observer_;
};

// Points of a cloud in metres.
std::vector<Eigen::Vector3d> cloud_points_m(const PointCloud& c) {
  const double k = c.unit == "mm" ? 1e-3 : 1.0;
  std::vector<Eigen::Vector3d> out;
  out.reserve(c.points->size());
  for (const auto& p : c.points->points) out.push_back(k * p.getVector3fMap().cast<double>());
  return out;
}

// A transform whose translation is in `unit_to_m` metres per unit, in metres.
Eigen::Isometry3d metric_transform(const Transform& T, double unit_to_m) {
  Eigen::Isometry3d out = T.T_to_from;
  out.translation() *= unit_to_m;
  return out;
}

class ObserveRegistration : public ObserverStage<RegistrationObserver> {
 public:
  static StageSpec spec() {
    return StageSpec("tasks.observe_registration", "target_registered / registration_lost from registration quality")
        .description(
            "Emits target_registered when a transform passes every plausibility check of "
            "registration_checks.hpp, registration_lost when a later one fails; one TaskEvents per transform. "
            "Checks: fitness >= min_fitness, RMSE <= max_rmse, tilt of the model's up <= max_tilt_deg; with the "
            "map and targets, every target within max_target_distance_mm of a map point; with the map, the model "
            "and viewpoint_mm, coverage of the map's footprint >= min_coverage; with the global transform and the "
            "model, agreement of global and fine within max_disagreement_mm. Metrics <node>.<check> (lengths in "
            "mm), <node>.passed, <node>.failed_check (first failed, or 'none').")
        .input<Transform>("transform", "registrations T_world_model (e.g. registration.icp's), translation in `unit`")
        .input<Transform>("global", "the global registration ICP started from, zipped", kPortOptional)
        .input<TargetPoints>("targets", "targets from the same registration (tasks.targets), zipped", kPortOptional)
        .input<PointCloud>("map", "the map registered onto (world, m or mm)", kPortLatched | kPortOptional)
        .input<PointCloud>("model", "the model's points (model frame, m or mm)", kPortLatched | kPortOptional)
        .input<Trajectory>("trajectory", "the SLAM's trajectory (world, m), for scene_motion",
                           kPortLatched | kPortOptional)
        .input<Trajectory>("measured", "the arm's measured camera poses (slam.orb 'measured'), for scene_motion",
                           kPortLatched | kPortOptional)
        .output<TaskEvents>("events", "one item per transform")
        .param(ParamSpec::real("min_fitness", 0.5).range(0, 1).help("NaN fitness fails unless 0"))
        .param(ParamSpec::real("max_rmse").optional().greater_than(0).help("in the transform's unit; NaN passes"))
        .param(ParamSpec::text("unit", "m").one_of({"m", "mm"}).help("unit of the transforms' translation and RMSE"))
        .param(ParamSpec::real("max_tilt_deg", 180).range(0, 180).unit("deg").help("180: no check"))
        .param(ParamSpec::reals("up", {0, 0, 1}).length(3, 3).help("vertical of the model frame and the world"))
        .param(ParamSpec::real("max_target_distance_mm", 10)
                   .greater_than(0)
                   .unit("mm")
                   .help("targets farther from every map point fail"))
        .param(ParamSpec::real("min_coverage", 0.5).range(0, 1).help("share of the map's footprint the model explains"))
        .param(ParamSpec::real("coverage_distance_mm", 6).greater_than(0).unit("mm").help("depth agreement"))
        .param(ParamSpec::real("coverage_cell_mm", 5).greater_than(0).unit("mm").help("footprint cell"))
        .param(ParamSpec::reals("viewpoint_mm", {})
                   .help("x y z, world: where the map was seen from; empty: no "
                         "coverage check"))
        .param(ParamSpec::real("max_disagreement_mm")
                   .optional()
                   .greater_than(0)
                   .unit("mm")
                   .help("RMS distance of the model moved by global and by fine"))
        .param(ParamSpec::real("max_scene_motion_mm")
                   .optional()
                   .greater_than(0)
                   .unit("mm")
                   .help("SLAM against measured camera path, low-passed (needs 'trajectory' and 'measured')"))
        .param(
            ParamSpec::real("scene_motion_window_s", 0.5).greater_than(0).unit("s").help("moving-average half width"));
  }
  void configure(const Params& p) override {
    unit_to_m_ = p.text("unit") == "mm" ? 1e-3 : 1.0;
    RegistrationCheckOptions o;
    o.min_fitness = p.real("min_fitness");
    if (p.has("max_rmse")) o.max_rmse = p.real("max_rmse") * unit_to_m_;
    o.max_tilt_deg = p.real("max_tilt_deg");
    const auto& up = p.reals("up");
    o.up = Eigen::Vector3d(up[0], up[1], up[2]);
    o.max_target_distance = p.real("max_target_distance_mm") * 1e-3;
    o.min_coverage = p.real("min_coverage");
    o.coverage_distance = p.real("coverage_distance_mm") * 1e-3;
    o.coverage_cell = p.real("coverage_cell_mm") * 1e-3;
    if (p.has("max_disagreement_mm")) o.max_disagreement = p.real("max_disagreement_mm") * 1e-3;
    if (p.has("max_scene_motion_mm")) o.max_scene_motion = p.real("max_scene_motion_mm") * 1e-3;
    o.scene_motion_window_s = p.real("scene_motion_window_s");
    const auto& vp = p.reals("viewpoint_mm");
    if (vp.size() == 3)
      viewpoint_ = Eigen::Vector3d(vp[0], vp[1], vp[2]) * 1e-3;
    else if (!vp.empty())
      throw ConfigError("viewpoint_mm needs 3 numbers (x y z), got " + std::to_string(vp.size()));
    if (auto problem = o.validate(); !problem.empty()) throw ConfigError(problem);
    options_ = o;
    observer_.emplace();
  }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto T = in.get<Transform>("transform");
    const double t = stamp(in, "transform", 0.0);
    RegistrationEvidence e;
    e.T_world_model = metric_transform(*T, unit_to_m_);
    e.fitness = T->fitness;
    e.rmse = T->rmse * unit_to_m_;
    if (auto g = in.get<Transform>("global")) e.global = metric_transform(*g, unit_to_m_);
    if (auto targets = in.get<TargetPoints>("targets"))
      for (const auto& tp : targets->points)
        if (tp.valid) e.targets.push_back(tp.position);
    if (!map_) {
      if (auto m = in.get<PointCloud>("map")) map_ = cloud_points_m(*m);
      if (auto m = in.get<PointCloud>("model")) model_ = cloud_points_m(*m);
      if (!map_) map_.emplace();
    }
    e.map = *map_;
    e.model = model_;
    e.viewpoint = viewpoint_;
    const auto centres = [](const Trajectory& tr) {
      std::vector<std::pair<double, Eigen::Vector3d>> c;
      for (const StampedPose& s : tr.poses) c.emplace_back(s.timestamp, s.T_world_camera.translation());
      return c;
    };
    if (auto tr = in.get<Trajectory>("trajectory")) e.slam_centres = centres(*tr);
    if (auto tr = in.get<Trajectory>("measured")) e.measured_centres = centres(*tr);
    if (std::isfinite(options_.max_scene_motion) && (e.slam_centres.empty() || e.measured_centres.empty()))
      context().warn(
          "max_scene_motion_mm is set but 'trajectory' or 'measured' has not arrived: scene_motion "
          "not checked");
    const RegistrationVerdict v = check_registration(e, options_);
    for (const auto& c : v.checks) {
      if (!c.evaluated) continue;
      const bool length = is_length_check(c.name);
      context().metric(length ? c.name + "_mm" : c.name, length ? c.value * 1e3 : c.value);
    }
    const RegistrationCheck* failed = v.first_failure();
    context().metric("passed", failed ? 0.0 : 1.0);
    context().metric("failed_check", failed ? failed->name : std::string("none"));
    const std::string detail = v.describe();
    if (failed)
      context().warn("registration not trusted: " + detail);
    else
      context().info("registration plausible: " + detail);
    emit_events(out, observer_->observe_verdict(t, failed == nullptr, detail), t);
    return Flow::kContinue;
  }

 private:
  RegistrationCheckOptions options_;
  double unit_to_m_ = 1.0;
  std::optional<Eigen::Vector3d> viewpoint_;
  std::optional<std::vector<Eigen::Vector3d>> map_;
  std::vector<Eigen::Vector3d> model_;
};

class ObserveTracking : public ObserverStage<TrackingObserver> {
 public:
  static StageSpec spec() {
    return StageSpec("tasks.observe_tracking", "tracking_lost / tracking_regained from a pose stream's valid flags")
        .input<CameraPose>("poses", "camera poses (e.g. SLAM's), valid = false when lost")
        .output<TaskEvents>("events", "one item per pose")
        .param(ParamSpec::integer("lost_frames", 1).min(1).help("consecutive invalid poses before tracking_lost"))
        .param(
            ParamSpec::integer("regained_frames", 1).min(1).help("consecutive valid poses before tracking_regained"));
  }
  void configure(const Params& p) override {
    TrackingObserverOptions o;
    o.lost_frames = static_cast<int>(p.integer("lost_frames"));
    o.regained_frames = static_cast<int>(p.integer("regained_frames"));
    observer_.emplace(o);
  }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto pose = in.get<CameraPose>("poses");
    const double t = stamp(in, "poses", pose->timestamp);
    emit_events(out, observer_->observe(t, pose->valid), t);
    return Flow::kContinue;
  }
};

class ObserveObject : public ObserverStage<ObjectObserver> {
 public:
  static StageSpec spec() {
    StageSpec s("tasks.observe_object", "object_recognised / lost / lifted (and at_tool) from a tracked object");
    s.description(
         "object_recognised after recognise_frames valid samples, object_lost after lost_frames invalid ones, "
         "object_lifted when it rose lift_mm above its lowest point since it last rested (rest: below "
         "rest_speed_mm_s for rest_time_s), object_at_tool / object_left_tool when a robot state stream gives the "
         "tool tip. The object must be in the world frame (tasks.object_to_world).")
        .input<TrackedObject>("object", "the tracked object (world)")
        .input<RobotState>("robot", "the robot, zipped with object, for object_at_tool", kPortOptional)
        .output<TaskEvents>("events", "one item per sample");
    add_object_observer_params(s);
    return s;
  }
  void configure(const Params& p) override { observer_.emplace(object_observer_options(p, context().node_name())); }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto o = in.get<TrackedObject>("object");
    if (o->valid && o->frame != "world")
      throw DataError("input 'object'", "tracked object '" + o->name + "' is in frame '" + o->frame +
                                            "'; convert it to the world with tasks.object_to_world");
    TrackedObject sample = *o;
    sample.timestamp = stamp(in, "object", o->timestamp);
    std::optional<Eigen::Vector3d> tip;
    if (auto r = in.get<RobotState>("robot")) tip = r->T_world_tool.translation();
    emit_events(out, observer_->observe(sample, tip ? &*tip : nullptr), sample.timestamp);
    return Flow::kContinue;
  }
};

class ObserveTool : public ObserverStage<ToolObserver> {
 public:
  static StageSpec spec() {
    StageSpec s("tasks.observe_tool", "tool_at_target, target_not_reachable, collision_warning, gripper events");
    s.description(
         "From a robot's state: tool_at_target (subject: the command's target) once per command when the robot "
         "reports it reached its goal with the tip within tool_tolerance_mm, target_not_reachable and "
         "collision_warning once per command, gripper_open (opening >= 0.95) and gripper_closed (<= 0.05) on change.")
        .input<RobotState>("robot", "the robot's state (robot.sim)")
        .output<TaskEvents>("events", "one item per state");
    add_tool_observer_params(s);
    return s;
  }
  void configure(const Params& p) override { observer_.emplace(tool_observer_options(p, context().node_name())); }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto r = in.get<RobotState>("robot");
    const double t = stamp(in, "robot", r->timestamp);
    emit_events(out, observer_->observe(*r), t);
    return Flow::kContinue;
  }
};

class MergeEvents : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("tasks.merge_events", "Joins up to four event streams item by item")
        .description(
            "Zips its connected inputs (one item of each per output item, streams of one source stay "
            "aligned) and concatenates their events in input order a, b, c, d.")
        .input<TaskEvents>("a", "events")
        .input<TaskEvents>("b", "events", kPortOptional)
        .input<TaskEvents>("c", "events", kPortOptional)
        .input<TaskEvents>("d", "events", kPortOptional)
        .output<TaskEvents>("events", "the union, one item per tick");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    TaskEvents merged;
    merged.timestamp = std::nan("");
    double t = std::nan("");
    for (const char* port : {"a", "b", "c", "d"}) {
      const auto e = in.get<TaskEvents>(port);
      if (!e) continue;
      if (std::isnan(t)) t = stamp(in, port, e->timestamp);
      merged.events.insert(merged.events.end(), e->events.begin(), e->events.end());
    }
    merged.timestamp = t;
    out.emit("events", std::move(merged), t);
    return Flow::kContinue;
  }
};

class ObjectToWorld : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("tasks.object_to_world", "Moves a tracked object from its camera frame into the world")
        .description(
            "p_world = T_world_camera p, v_world = R v. An object already in the world passes unchanged; "
            "one seen while the pose is not valid becomes not valid.")
        .input<TrackedObject>("object", "the tracked object, frame 'camera' (or 'world')")
        .input<CameraPose>("poses", "T_world_camera of the frame it was seen in, zipped")
        .output<TrackedObject>("object", "the object, frame 'world'");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto o = in.get<TrackedObject>("object");
    const auto pose = in.get<CameraPose>("poses");
    TrackedObject w = *o;
    if (o->frame != "world") {
      if (o->frame != "camera")
        throw DataError("input 'object'", "tracked object '" + o->name + "' in unknown frame '" + o->frame +
                                              "' (expected camera or world)");
      w.position = pose->T_world_camera * o->position;
      w.velocity = pose->T_world_camera.linear() * o->velocity;
      w.frame = "world";
      w.valid = o->valid && pose->valid;
    }
    out.emit("object", std::move(w), in.timestamp("object"));
    return Flow::kContinue;
  }
};

class ObjectFromMetrics : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("tasks.object_from_metrics", "A tracked object from a tracker's per-frame Metrics")
        .description(
            "For segmentation.track_template's 'track': valid when tracked > 0.5 and x, y, z are finite; "
            "velocity from vx, vy, vz, confidence from score, pixel from u, v.")
        .input<Metrics>("track", "the tracker's per-frame numbers")
        .output<TrackedObject>("object", "one per item")
        .param(ParamSpec::text("name", "catheter").help("the object's name (the procedure's target)"))
        .param(ParamSpec::text("frame", "camera").one_of({"camera", "world"}).help("frame of x, y, z"));
  }
  void configure(const Params& p) override {
    name_ = p.text("name");
    frame_ = p.text("frame");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto m = in.get<Metrics>("track");
    out.emit("object", object_from_metrics(*m, name_, frame_), in.timestamp("track"));
    return Flow::kContinue;
  }

 private:
  std::string name_, frame_;
};

}  // namespace
}  // namespace mspipe::tasks

MSPIPE_STAGE(mspipe::tasks::ObserveRegistration)
MSPIPE_STAGE(mspipe::tasks::ObserveTracking)
MSPIPE_STAGE(mspipe::tasks::ObserveObject)
MSPIPE_STAGE(mspipe::tasks::ObserveTool)
MSPIPE_STAGE(mspipe::tasks::MergeEvents)
MSPIPE_STAGE(mspipe::tasks::ObjectToWorld)
MSPIPE_STAGE(mspipe::tasks::ObjectFromMetrics)
