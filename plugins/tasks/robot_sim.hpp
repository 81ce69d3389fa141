// A simulated patient-side arm with a remote centre of motion (rcm_arm.hpp):
// takes the dispatcher's commands, moves the tool tip along straight lines at
// bounded Cartesian and joint speeds in fixed time steps, and reports its
// state every step.
//
// - Workspace: a command whose waypoint, or the straight path to it, needs a
//   joint beyond its limits is refused as a whole (RobotState::unreachable,
//   with the waypoint, the joint and the bound); the arm then stays still.
// - Positioning error: the arm settles at each waypoint with a seeded joint
//   error, drawn per waypoint, whose 3-D RMS at the tip is `position_noise`
//   (the da Vinci's ~1 mm). Being a joint error it keeps the RCM constraint.
//   The reported pose is the arm's actual pose.
// - Frames: world (the calibration board) <- base (origin at the RCM) <- tool
//   tip, and optionally the camera through a hand-eye transform T_tool_camera
//   (an endoscope holder).
// - Clearance: with a collision model, the path (and the shaft at each
//   waypoint) is checked against every structure except the command's
//   contact labels; a pass nearer than `clearance` sets collision_warning.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "collision.hpp"
#include "mspipe/payloads/task.hpp"
#include "rcm_arm.hpp"

namespace mspipe::tasks {

struct RobotSimOptions {
  RcmArmLimits limits;
  /// T_world_base: the RCM's place and the shaft's zero direction in the world.
  Eigen::Isometry3d T_world_base = default_base();
  std::optional<Eigen::Isometry3d> T_tool_camera;  ///< hand-eye; reports the camera pose when set
  Joints initial_joints = Joints(0.0, 0.0, 0.06, 0.0);
  double initial_gripper = 1.0;  ///< opening, 0 closed .. 1 open
  double dt = 0.01;              ///< s per control step
  double max_speed = 0.02;       ///< m/s of the tip along its path
  /// rad/s, rad/s, m/s, rad/s (35 deg/s, 35 deg/s, 50 mm/s, 90 deg/s)
  Joints max_joint_speed = Joints(35.0 * M_PI / 180.0, 35.0 * M_PI / 180.0, 0.05, 90.0 * M_PI / 180.0);
  double position_noise = 0.001;  ///< m, 3-D RMS of the settling error; 0: exact
  std::uint64_t seed = 1;
  double gripper_time = 0.5;  ///< s from fully open to closed
  double path_step = 0.001;   ///< m between samples of the path (workspace and clearance checks)
  double clearance = 0.005;   ///< m
  bool check_shaft = true;
  bool stop_on_collision = false;  ///< refuse commands whose path violates the clearance

  /// RCM at world (0.06, 0, 0.15) m with the shaft pointing down (world -z):
  /// above the synthetic scene's pelvis (docs/synthetic_scene.md).
  static Eigen::Isometry3d default_base();
  /// Names the field, the value and the bound.
  std::string validate() const;
};

class RobotSim {
 public:
  explicit RobotSim(const RobotSimOptions& options);

  void set_obstacles(std::shared_ptr<const CollisionModel> model) { obstacles_ = std::move(model); }
  /// Sets the clock (before the first step).
  void set_time(double t);
  /// A new sequence re-plans: workspace check of every waypoint and of the
  /// straight path from the current tip, clearance check, a new settling
  /// error per waypoint. The same sequence updates the waypoints (follow),
  /// keeping the settling errors.
  void command(const SurgemeCommand& command);
  /// One control step; returns the state at the new time.
  const RobotState& step();

  const RobotState& state() const { return state_; }
  double time() const { return time_; }
  const Joints& joints() const { return q_; }
  Eigen::Vector3d tip_world() const;
  /// T_world_camera through the hand-eye, when one is set.
  std::optional<Eigen::Isometry3d> camera_pose() const;
  const RcmArm& arm() const { return arm_; }
  const RobotSimOptions& options() const { return options_; }
  /// Simulation bookkeeping reported in RobotState::holding.
  void set_holding(const std::string& object) { state_.holding = object; }

 private:
  void plan();
  void fill_state(const Eigen::Vector3d& previous_tip);
  Joints draw_noise(const Joints& nominal);

  RobotSimOptions options_;
  RcmArm arm_;
  std::shared_ptr<const CollisionModel> obstacles_;
  std::mt19937_64 rng_;
  double time_ = 0.0;
  Joints q_;
  double gripper_ = 1.0;

  SurgemeCommand command_;
  bool has_command_ = false;
  bool refused_ = false;
  std::vector<Joints> noise_;           // per waypoint
  std::vector<Joints> goal_joints_;     // per waypoint, with the settling error
  std::vector<Eigen::Vector3d> goals_;  // base frame tips of goal_joints_
  std::size_t next_ = 0;
  RobotState state_;
};

}  // namespace mspipe::tasks
