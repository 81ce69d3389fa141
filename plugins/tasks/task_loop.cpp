#include "task_loop.hpp"

#include <cmath>

#include "mspipe/error.hpp"

namespace mspipe::tasks {

std::string TaskLoopOptions::validate() const {
  if (auto p = supervisor.validate(); !p.empty()) return p;
  if (auto p = robot.validate(); !p.empty()) return p;
  if (auto p = tool.validate(); !p.empty()) return p;
  if (auto p = object.validate(); !p.empty()) return p;
  if (!(timeout > 0)) return "timeout must be > 0 s, got " + std::to_string(timeout);
  if (!(perception_period > 0)) return "perception_period must be > 0 s, got " + std::to_string(perception_period);
  return {};
}

TaskLoop::TaskLoop(std::shared_ptr<const Procedure> procedure, const TaskLoopOptions& options)
    : procedure_(std::move(procedure)),
      options_(options),
      supervisor_(procedure_, options.supervisor),
      dispatcher_(*procedure_),
      board_(*procedure_),
      groundtruth_(*procedure_),
      robot_(options.robot),
      tool_observer_(options.tool),
      object_observer_(options.object) {
  if (auto problem = options_.validate(); !problem.empty()) throw UsageError("TaskLoop: " + problem);
}

void TaskLoop::set_groundtruth(const TargetPoints& points) {
  groundtruth_.update(points);
  has_groundtruth_ = true;
}

void TaskLoop::set_object_truth(const Eigen::Vector3d& position) { object_truth_ = position; }

std::string TaskLoop::outcome() const {
  if (supervisor_.outcome() == Outcome::kRunning) return "incomplete";
  return to_string(supervisor_.outcome());
}

void TaskLoop::start(double t) {
  started_ = true;
  robot_.set_time(t);
  supervisor_.start(t);
  states_.push_back(robot_.state());
  dispatch();
}

void TaskLoop::deliver(const std::vector<TaskEvent>& events) {
  for (const TaskEvent& e : events) {
    events_.push_back(e);
    supervisor_.handle(e);
  }
}

void TaskLoop::dispatch(int depth) {
  const auto r = dispatcher_.dispatch(supervisor_, board_, supervisor_.now());
  if (r.changed) {
    robot_.command(r.command);
    commands_.push_back(r.command);
    const RobotState& s = robot_.state();
    if (s.unreachable) ++stats_.refusals;
    if (s.collision_warning && clearance_counted_ != s.command_sequence) {
      clearance_counted_ = s.command_sequence;
      ++stats_.collision_warnings;
      stats_.min_clearance = std::min(stats_.min_clearance, s.clearance);
    }
  }
  if (r.problem && depth < 4) {
    deliver({*r.problem});
    dispatch(depth + 1);
  }
}

void TaskLoop::observe_object(double t) {
  if (!object_) return;
  TrackedObject o = *object_;
  o.timestamp = t;
  const Eigen::Vector3d tip = robot_.tip_world();
  deliver(object_observer_.observe(o, &tip));
}

void TaskLoop::robot_step() {
  const RobotState& s = robot_.step();
  ++stats_.steps;
  stats_.path_length += s.speed * robot_.options().dt;
  stats_.max_speed = std::max(stats_.max_speed, s.speed);
  const Eigen::Vector3d tip = s.T_world_tool.translation();
  if (options_.simulate_grasp && object_ && object_->valid) {
    if (holding_.empty() && s.gripper <= options_.tool.closed_threshold &&
        (object_->position - tip).norm() <= options_.object.grasp_reach) {
      holding_ = object_->name;
      grasp_offset_ = object_->position - tip;
      GraspRecord g;
      g.time = s.timestamp;
      g.state = supervisor_.current_name();
      g.tip = tip;
      g.observed = object_->position;
      g.has_truth = object_truth_.has_value();
      if (object_truth_) g.truth = *object_truth_;
      grasps_.push_back(g);
      object_simulated_ = true;
      robot_.set_holding(holding_);
    } else if (!holding_.empty() && s.gripper >= options_.tool.open_threshold) {
      holding_.clear();
      robot_.set_holding("");
    }
    if (!holding_.empty()) {
      object_->position = tip + grasp_offset_;
      object_->velocity = Eigen::Vector3d::Zero();
      board_.update(*object_);
    }
  }
  states_.push_back(robot_.state());
  std::vector<TaskEvent> events = tool_observer_.observe(robot_.state());
  for (const TaskEvent& e : events) {
    if (e.name != "tool_at_target") continue;
    ReachRecord r;
    r.time = s.timestamp;
    r.state = supervisor_.current_name();
    r.target = s.command_target;
    r.tip = tip;
    r.goal = s.goal_world;
    r.error = (tip - s.goal_world).norm();
    if (has_groundtruth_) {
      if (auto w = surgeme_waypoints(supervisor_.current_state(), groundtruth_); w && !w->empty())
        r.groundtruth_error = (tip - w->back()).norm();
    }
    reaches_.push_back(r);
  }
  supervisor_.advance(s.timestamp);
  deliver(events);
  dispatch();
  if (robot_.time() - supervisor_.start_time() > options_.timeout) timed_out_ = true;
}

void TaskLoop::input(double t, const std::vector<TaskEvent>& events, const TargetPoints* targets,
                     const TrackedObject* object) {
  if (object && object->valid && object->frame != "world")
    throw DataError(
        "TrackedObject '" + object->name + "'",
        "position in frame '" + object->frame + "', expected 'world' (convert it with tasks.object_to_world)");
  if (!started_) start(t);
  if (finished()) return;
  const double dt = robot_.options().dt;
  while (!finished() && robot_.time() + dt <= t + 1e-9) robot_step();
  if (finished()) return;
  supervisor_.advance(t);
  if (targets) board_.update(*targets);
  std::vector<TaskEvent> all = events;
  if (object) {
    if (object_simulated_ && object_) {
      // The arm has moved the object: the simulation knows where it is.
      object_->valid = object->valid || !holding_.empty();
    } else {
      object_ = *object;
    }
    board_.update(*object_);
    TrackedObject o = *object_;
    o.timestamp = t;
    const Eigen::Vector3d tip = robot_.tip_world();
    const auto seen = object_observer_.observe(o, &tip);
    all.insert(all.end(), seen.begin(), seen.end());
  }
  deliver(all);
  dispatch();
}

void TaskLoop::run_out() {
  if (!started_) return;
  double next = robot_.time() + options_.perception_period;
  while (!finished()) {
    robot_step();
    if (!finished() && object_ && robot_.time() >= next - 1e-9) {
      observe_object(robot_.time());
      dispatch();
      next += options_.perception_period;
    }
  }
}

}  // namespace mspipe::tasks
