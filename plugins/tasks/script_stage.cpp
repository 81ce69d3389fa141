// tasks.script: a scripted scenario as aligned streams (source adapter over
// script.hpp): events, targets, a registration transform, a tracked object
// and a camera pose, one item each per tick.
#include <cmath>

#include "mspipe/payloads/pose.hpp"
#include "mspipe/payloads/task.hpp"
#include "mspipe/payloads/tracked_object.hpp"
#include "mspipe/payloads/transform.hpp"
#include "mspipe/plugin.hpp"
#include "script.hpp"

namespace mspipe::tasks {
namespace {

std::vector<std::pair<double, double>> intervals(const std::vector<double>& v, const std::string& what,
                                                 const std::string& node) {
  if (v.size() % 2 != 0)
    throw ConfigError(node + ": '" + what + "' needs pairs FROM TO (seconds), got " + std::to_string(v.size()) +
                      " numbers");
  std::vector<std::pair<double, double>> out;
  for (std::size_t i = 0; i < v.size(); i += 2) out.emplace_back(v[i], v[i + 1]);
  return out;
}

class ScriptStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("tasks.script", "A scripted scenario: events, targets, registration, object and pose over time")
        .description(
            "Ticks at rate_hz from 0 to duration_s. Each tick emits on every output: the scripted events of "
            "[t, t + 1/rate) ('TIME EVENT [SUBJECT]' lines, e.g. '20 reset_by_surgeon'), the targets (no points "
            "before targets_from_s), a registration transform (identity into the world, fitness `fitness` from "
            "targets_from_s on, 0 before), the object (keyframes t x y z in s and mm, linear in between; valid "
            "inside the object_visible intervals, always when none) and a camera pose (not valid inside the "
            "tracking_lost intervals).")
        .output<TaskEvents>("events", "scripted events (surgeon commands, ...)")
        .output<TargetPoints>("targets", "named targets, world, metres")
        .output<Transform>("transform", "a registration of the given fitness (for tasks.observe_registration)")
        .output<TrackedObject>("object", "the scripted object, world")
        .output<CameraPose>("pose", "a camera pose whose valid flag follows tracking_lost")
        .param(ParamSpec::real("rate_hz", 30).greater_than(0).unit("Hz").help("ticks per second"))
        .param(ParamSpec::real("duration_s", 30).greater_than(0).unit("s").help("length of the script"))
        .param(ParamSpec::texts("events", {}).help("'TIME EVENT [SUBJECT]' per entry"))
        .param(ParamSpec::texts("target_names", {}).help("one name per target"))
        .param(ParamSpec::reals("target_positions_mm", {}).unit("mm").help("x y z per target, world"))
        .param(ParamSpec::texts("target_labels", {}).help("organ per target (optional, one per name)"))
        .param(ParamSpec::real("targets_from_s", 0).min(0).unit("s").help("when the targets become known"))
        .param(ParamSpec::real("fitness", 1.0).range(0, 1).help("of the scripted registration"))
        .param(ParamSpec::text("object_name", "").help("the tracked object's name; empty: none"))
        .param(ParamSpec::reals("object_keyframes", {}).help("t x y z per keyframe (s, mm, world)"))
        .param(ParamSpec::reals("object_visible", {}).unit("s").help("FROM TO pairs; empty: always visible"))
        .param(ParamSpec::reals("tracking_lost", {}).unit("s").help("FROM TO pairs without a valid camera pose"));
  }

  void configure(const Params& p) override {
    const std::string& node = context().node_name();
    rate_ = p.real("rate_hz");
    count_ = static_cast<std::uint64_t>(std::floor(p.real("duration_s") * rate_ + 1e-9)) + 1;
    context().expect_items(count_);
    try {
      script_.events = Script::parse_events(p.texts("events"));
    } catch (const ConfigError& e) {
      throw ConfigError(node + ": " + e.what());
    }
    const auto& names = p.texts("target_names");
    const auto& pos = p.reals("target_positions_mm");
    const auto& labels = p.texts("target_labels");
    if (pos.size() != 3 * names.size())
      throw ConfigError(node + ": 'target_positions_mm' needs 3 numbers per name in 'target_names' (" +
                        std::to_string(names.size()) + " names, " + std::to_string(pos.size()) + " numbers)");
    if (!labels.empty() && labels.size() != names.size())
      throw ConfigError(node + ": 'target_labels' needs one entry per name");
    for (std::size_t i = 0; i < names.size(); ++i) {
      TargetPoint t;
      t.name = names[i];
      t.position = Eigen::Vector3d(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]) * 1e-3;
      if (!labels.empty()) t.label = labels[i];
      script_.targets.push_back(t);
    }
    script_.targets_from = p.real("targets_from_s");
    script_.fitness = p.real("fitness");
    script_.object_name = p.text("object_name");
    const auto& k = p.reals("object_keyframes");
    if (k.size() % 4 != 0)
      throw ConfigError(node + ": 'object_keyframes' needs t x y z per keyframe, got " + std::to_string(k.size()) +
                        " numbers");
    for (std::size_t i = 0; i < k.size(); i += 4)
      script_.object_keyframes.push_back({k[i], Eigen::Vector3d(k[i + 1], k[i + 2], k[i + 3]) * 1e-3});
    script_.object_visible = intervals(p.reals("object_visible"), "object_visible", node);
    script_.tracking_lost = intervals(p.reals("tracking_lost"), "tracking_lost", node);
    if (!script_.object_name.empty() || !script_.object_keyframes.empty()) {
      if (script_.object_name.empty()) throw ConfigError(node + ": 'object_keyframes' is set but 'object_name' is not");
    }
    if (auto problem = script_.validate(); !problem.empty()) throw ConfigError(node + ": " + problem);
  }

  Flow process(const Inputs&, Outputs& out) override {
    if (tick_ >= count_ || context().stop_requested()) return Flow::kEndOfStream;
    const double t = static_cast<double>(tick_) / rate_;
    const double next = static_cast<double>(tick_ + 1) / rate_;
    ++tick_;
    TaskEvents e;
    e.timestamp = t;
    e.events = script_.events_between(t, next);
    for (auto& ev : e.events) ev.time = t;
    out.emit("events", std::move(e), t);
    out.emit("targets", script_.targets_at(t), t);
    Transform T;
    T.from_frame = "model";
    T.to_frame = "world";
    T.fitness = t >= script_.targets_from ? script_.fitness : 0.0;
    out.emit("transform", T, t);
    out.emit("object", script_.object_at(t), t);
    CameraPose pose;
    pose.timestamp = t;
    pose.valid = script_.pose_valid_at(t);
    out.emit("pose", pose, t);
    return Flow::kContinue;
  }

 private:
  Script script_;
  double rate_ = 30;
  std::uint64_t count_ = 0, tick_ = 0;
};

}  // namespace
}  // namespace mspipe::tasks

MSPIPE_STAGE(mspipe::tasks::ScriptStage)
