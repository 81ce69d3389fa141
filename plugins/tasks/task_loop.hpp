// The closed loop of the thesis's supervisory controller on the simulated arm:
// supervisor -> dispatcher -> robot -> tool observer -> supervisor, every
// control step, with perception (events, registered targets, a tracked
// object) arriving on its own clock. Pipelines are acyclic, so the loop
// between the supervisor and the robot lives here, in one place; the parts
// are the same classes the separate stages use.
//
//   TaskLoop loop(procedure, options);
//   loop.input(t, events, &targets, &object);  // simulates the arm up to t, then applies the perception
//   ...
//   loop.run_out();                            // no more perception: runs to the end or the timeout
//
// Simulation of grasping (simulate_grasp): when the gripper closes with the
// tracked object within grasp reach, the arm holds it and carries it, and the
// object's observed position is replaced by the simulated one from then on.
#pragma once

#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "collision.hpp"
#include "dispatcher.hpp"
#include "mspipe/payloads/task.hpp"
#include "mspipe/payloads/tracked_object.hpp"
#include "observers.hpp"
#include "procedure.hpp"
#include "robot_sim.hpp"
#include "supervisor.hpp"

namespace mspipe::tasks {

struct TaskLoopOptions {
  SupervisorOptions supervisor;
  RobotSimOptions robot;
  ToolObserverOptions tool;
  ObjectObserverOptions object;
  bool simulate_grasp = true;
  double timeout = 300.0;                 ///< s after the start; then the run stops, outcome "incomplete"
  double perception_period = 1.0 / 30.0;  ///< s between object observations once the inputs ended
  std::string validate() const;
};

/// A command finished by the tool: where the tip stopped.
struct ReachRecord {
  double time = 0.0;
  std::string state;  ///< "phase/action/state"
  std::string target;
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();   ///< world
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();  ///< the commanded goal
  double error = 0.0;                              ///< |tip - goal|, m
  /// |tip - the goal computed from the ground-truth targets|, m (NaN without ground truth).
  double groundtruth_error = std::numeric_limits<double>::quiet_NaN();
};

/// The simulated grasp closing on the object: where the tip was, where the
/// loop saw the object and, with ground truth, where the object really was.
struct GraspRecord {
  double time = 0.0;
  std::string state;                                   ///< "phase/action/state" when the gripper closed on it
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();       ///< world
  Eigen::Vector3d observed = Eigen::Vector3d::Zero();  ///< the tracked object (world)
  bool has_truth = false;
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();  ///< the last ground truth given (set_object_truth)
};

struct TaskLoopStats {
  int steps = 0;
  double path_length = 0.0;                                        ///< m travelled by the tip
  double max_speed = 0.0;                                          ///< m/s, over the steps
  double min_clearance = std::numeric_limits<double>::infinity();  ///< m, over the commands (within the clearance)
  int collision_warnings = 0;
  int refusals = 0;
};

class TaskLoop {
 public:
  TaskLoop(std::shared_ptr<const Procedure> procedure, const TaskLoopOptions& options);

  void set_obstacles(std::shared_ptr<const CollisionModel> model) { robot_.set_obstacles(std::move(model)); }
  /// Ground-truth target positions, for ReachRecord::groundtruth_error.
  void set_groundtruth(const TargetPoints& points);
  /// The object's true position (world) at the next input's time, for GraspRecord::truth.
  void set_object_truth(const Eigen::Vector3d& position);

  /// Perception at time t (the first call starts the procedure at t).
  /// A valid `object` must be in the world frame (DataError otherwise).
  void input(double t, const std::vector<TaskEvent>& events, const TargetPoints* targets = nullptr,
             const TrackedObject* object = nullptr);
  /// Runs on without new perception until the procedure ends or the timeout.
  void run_out();

  bool finished() const { return supervisor_.finished() || timed_out_; }
  bool timed_out() const { return timed_out_; }
  /// "success", "failure", or "incomplete" (time or input ran out first).
  std::string outcome() const;

  /// What happened since the last take: every robot state, every new or
  /// updated command, every event delivered to the supervisor.
  std::vector<RobotState> take_states() { return std::exchange(states_, {}); }
  std::vector<SurgemeCommand> take_commands() { return std::exchange(commands_, {}); }
  std::vector<TaskEvent> take_events() { return std::exchange(events_, {}); }

  const Supervisor& supervisor() const { return supervisor_; }
  const RobotSim& robot() const { return robot_; }
  const std::vector<ReachRecord>& reaches() const { return reaches_; }
  const std::vector<GraspRecord>& grasps() const { return grasps_; }
  const TaskLoopStats& stats() const { return stats_; }
  /// The object as the loop sees it (simulated once grasped), if any was seen.
  const std::optional<TrackedObject>& object() const { return object_; }

 private:
  void start(double t);
  void robot_step();
  void observe_object(double t);
  void deliver(const std::vector<TaskEvent>& events);
  void dispatch(int depth = 0);

  std::shared_ptr<const Procedure> procedure_;
  TaskLoopOptions options_;
  Supervisor supervisor_;
  Dispatcher dispatcher_;
  TargetBoard board_, groundtruth_;
  bool has_groundtruth_ = false;
  RobotSim robot_;
  ToolObserver tool_observer_;
  ObjectObserver object_observer_;
  bool started_ = false, timed_out_ = false;
  std::optional<TrackedObject> object_;
  bool object_simulated_ = false;
  std::string holding_;
  Eigen::Vector3d grasp_offset_ = Eigen::Vector3d::Zero();
  std::vector<RobotState> states_;
  std::vector<SurgemeCommand> commands_;
  std::vector<TaskEvent> events_;
  std::vector<ReachRecord> reaches_;
  std::vector<GraspRecord> grasps_;
  std::optional<Eigen::Vector3d> object_truth_;
  TaskLoopStats stats_;
  std::uint64_t clearance_counted_ = 0;
};

}  // namespace mspipe::tasks
