// Observers (thesis section 4.2): functions of the system's state that output
// the logical description of the surgery, as events. Each is a small class
// fed one sample at a time; it emits an event when its condition changes, so
// its output is a sparse stream of edges (observer_events.hpp lists them).
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mspipe/payloads/task.hpp"
#include "mspipe/payloads/tracked_object.hpp"

namespace mspipe::tasks {

/// target_registered / registration_lost from a registration's quality.
struct RegistrationObserverOptions {
  double min_fitness = 0.5;                                   ///< a NaN fitness fails unless this is 0
  double max_rmse = std::numeric_limits<double>::infinity();  ///< in the transform's unit; a NaN RMSE passes
  std::string validate() const;
};

class RegistrationObserver {
 public:
  explicit RegistrationObserver(RegistrationObserverOptions options = {});
  std::vector<TaskEvent> observe(double t, double fitness, double rmse);
  /// A registration judged elsewhere (registration_checks.hpp); `detail` goes into the event.
  std::vector<TaskEvent> observe_verdict(double t, bool ok, const std::string& detail);
  bool registered() const { return registered_; }

 private:
  RegistrationObserverOptions options_;
  bool registered_ = false;
};

/// tracking_lost / tracking_regained from a pose stream's valid flags.
struct TrackingObserverOptions {
  int lost_frames = 1;      ///< consecutive invalid poses before tracking_lost
  int regained_frames = 1;  ///< consecutive valid poses before tracking_regained
  std::string validate() const;
};

class TrackingObserver {
 public:
  explicit TrackingObserver(TrackingObserverOptions options = {});
  std::vector<TaskEvent> observe(double t, bool valid);
  bool lost() const { return lost_; }

 private:
  TrackingObserverOptions options_;
  bool lost_ = false;
  int run_ = 0;  // consecutive samples disagreeing with the current state
};

/// object_recognised / object_lost / object_lifted, and object_at_tool /
/// object_left_tool when the tool tip is known.
struct ObjectObserverOptions {
  int recognise_frames = 3;                       ///< consecutive valid samples before object_recognised
  int lost_frames = 5;                            ///< consecutive invalid samples before object_lost
  double lift = 0.015;                            ///< m: rise above the lowest point since the object last rested
  double rest_speed = 0.005;                      ///< m/s: below this the object rests (re-arms object_lifted)
  double rest_time = 0.3;                         ///< s at rest before re-arming
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  ///< world's vertical (normalised on use)
  double grasp_reach = 0.004;  ///< m: object_at_tool within this distance of the tip (left beyond 1.5x)
  std::string validate() const;
};

class ObjectObserver {
 public:
  explicit ObjectObserver(ObjectObserverOptions options = {});
  /// One sample; `tool_tip` (world) enables the object_at_tool events.
  std::vector<TaskEvent> observe(const TrackedObject& object, const Eigen::Vector3d* tool_tip = nullptr);
  bool recognised() const { return recognised_; }
  bool at_tool() const { return at_tool_; }

 private:
  ObjectObserverOptions options_;
  bool recognised_ = false;
  bool at_tool_ = false;
  int valid_run_ = 0, invalid_run_ = 0;
  bool armed_ = false;
  double lowest_ = 0.0;      // lowest height since armed
  double rest_since_ = 0.0;  // when the object came to rest (disarmed)
  bool resting_ = false;
  bool has_last_ = false;
  double last_t_ = 0.0;
  Eigen::Vector3d last_p_ = Eigen::Vector3d::Zero();
};

/// tool_at_target, target_not_reachable, collision_warning (each once per
/// command) and gripper_open / gripper_closed from a robot's state.
struct ToolObserverOptions {
  double tolerance = 0.003;  ///< m between the tip and the command's goal
  double open_threshold = 0.95;
  double closed_threshold = 0.05;
  std::string validate() const;
};

class ToolObserver {
 public:
  explicit ToolObserver(ToolObserverOptions options = {});
  std::vector<TaskEvent> observe(const RobotState& state);

 private:
  ToolObserverOptions options_;
  std::uint64_t at_target_sent_ = 0, unreachable_sent_ = 0, collision_sent_ = 0;
  int gripper_ = -1;  // -1 unknown, 0 closed, 1 open, 2 between
};

}  // namespace mspipe::tasks
