#include "robot_sim.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mspipe/error.hpp"

namespace mspipe::tasks {

namespace {
std::string format_mm(const Eigen::Vector3d& p) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << "(" << p.x() * 1e3 << ", " << p.y() * 1e3 << ", " << p.z() * 1e3 << ") mm";
  return s.str();
}
std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

Eigen::Isometry3d RobotSimOptions::default_base() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();  // half a turn about x: base z = world -z
  T.translation() = Eigen::Vector3d(0.06, 0.0, 0.15);
  return T;
}

std::string RobotSimOptions::validate() const {
  if (auto p = limits.validate(); !p.empty()) return p;
  if (!(dt > 0 && dt <= 1)) return "dt must be in (0, 1] s, got " + num(dt);
  if (!(max_speed > 0)) return "max_speed must be > 0 m/s, got " + num(max_speed);
  for (int i = 0; i < 4; ++i)
    if (!(max_joint_speed[i] > 0))
      return std::string("max_joint_speed of ") + joint_name(i) + " must be > 0, got " + num(max_joint_speed[i]);
  if (!(position_noise >= 0 && position_noise <= 0.05))
    return "position_noise must be in [0, 0.05] m, got " + num(position_noise);
  if (!(gripper_time > 0)) return "gripper_time must be > 0 s, got " + num(gripper_time);
  if (!(initial_gripper >= 0 && initial_gripper <= 1))
    return "initial_gripper must be in [0, 1], got " + num(initial_gripper);
  if (!(path_step > 0)) return "path_step must be > 0 m, got " + num(path_step);
  if (!(clearance >= 0)) return "clearance must be >= 0 m, got " + num(clearance);
  std::string why;
  if (!RcmArm(limits).within_limits(initial_joints, &why)) return "initial_joints: " + why;
  const Eigen::Matrix3d R = T_world_base.linear();
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || R.determinant() < 0)
    return "T_world_base must be a rigid transform (orthonormal rotation, determinant +1)";
  return {};
}

RobotSim::RobotSim(const RobotSimOptions& options) : options_(options), arm_(options.limits), rng_(options.seed) {
  if (auto problem = options_.validate(); !problem.empty()) throw UsageError("RobotSim: " + problem);
  q_ = options_.initial_joints;
  gripper_ = options_.initial_gripper;
  fill_state(RcmArm::forward(q_).translation());
  state_.speed = 0;
}

void RobotSim::set_time(double t) {
  time_ = t;
  state_.timestamp = t;
}

Eigen::Vector3d RobotSim::tip_world() const { return options_.T_world_base * RcmArm::forward(q_).translation(); }

std::optional<Eigen::Isometry3d> RobotSim::camera_pose() const {
  if (!options_.T_tool_camera) return std::nullopt;
  return options_.T_world_base * RcmArm::forward(q_) * *options_.T_tool_camera;
}

Joints RobotSim::draw_noise(const Joints& nominal) {
  if (options_.position_noise <= 0) return Joints::Zero();
  // Per-axis sigma such that the 3-D RMS is position_noise; angular errors
  // scaled by the lever arm so that each displaces the tip by sigma.
  const double sigma = options_.position_noise / std::sqrt(3.0);
  std::normal_distribution<double> n(0.0, 1.0);
  const double d = nominal[2];
  const double lever_yaw = std::max(d * std::cos(nominal[1]), 1e-3);
  const double a = n(rng_), b = n(rng_), c = n(rng_);
  return Joints(a * sigma / lever_yaw, b * sigma / d, c * sigma, 0.0);
}

void RobotSim::command(const SurgemeCommand& c) {
  const bool same = has_command_ && c.sequence == command_.sequence;
  const bool grew = same && c.waypoints.size() != command_.waypoints.size();
  command_ = c;
  has_command_ = true;
  if (!same) {
    noise_.clear();
    next_ = 0;
  } else if (grew) {
    next_ = 0;
  } else if (!c.waypoints.empty()) {
    next_ = std::min(next_, c.waypoints.size() - 1);  // the goal moved: go after it again
  }
  plan();
  fill_state(RcmArm::forward(q_).translation());
  state_.speed = 0;
}

void RobotSim::plan() {
  refused_ = false;
  state_.unreachable = false;
  state_.unreachable_reason.clear();
  state_.collision_warning = false;
  state_.clearance = std::numeric_limits<double>::infinity();
  state_.nearest_structure.clear();
  goal_joints_.clear();
  goals_.clear();
  const Eigen::Isometry3d base_world = options_.T_world_base.inverse();
  const double roll = q_[3];
  auto refuse = [&](std::string why) {
    refused_ = true;
    state_.unreachable = true;
    state_.unreachable_reason = std::move(why);
    goal_joints_.clear();
    goals_.clear();
  };
  // A follow update keeps going to the same waypoint index.
  const std::size_t first = std::min(next_, command_.waypoints.size());
  Eigen::Vector3d from = RcmArm::forward(q_).translation();
  std::vector<Eigen::Vector3d> samples;  // base frame, for the clearance check
  for (std::size_t k = 0; k < command_.waypoints.size(); ++k) {
    const Eigen::Vector3d nominal = base_world * command_.waypoints[k];
    std::string why;
    const auto qn = arm_.inverse(nominal, roll, &why);
    if (!qn) {
      refuse("waypoint " + std::to_string(k + 1) + " at " + format_mm(command_.waypoints[k]) + " (world): " + why);
      return;
    }
    if (noise_.size() <= k) noise_.push_back(draw_noise(*qn));
    const Joints qg = arm_.clamp(*qn + noise_[k]);
    goal_joints_.push_back(qg);
    goals_.push_back(RcmArm::forward(qg).translation());
    if (k < first) continue;  // already passed
    const Eigen::Vector3d to = goals_.back();
    const double len = (to - from).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / options_.path_step)));
    for (int i = 1; i <= n; ++i) {
      const Eigen::Vector3d p = from + (to - from) * (static_cast<double>(i) / n);
      if (!arm_.inverse(p, roll, &why)) {
        refuse("the straight path to waypoint " + std::to_string(k + 1) + " leaves the workspace at " +
               format_mm(options_.T_world_base * p) + " (world): " + why);
        return;
      }
      samples.push_back(p);
    }
    if (options_.check_shaft) {
      const int m = std::max(1, static_cast<int>(std::ceil(to.norm() / options_.path_step)));
      for (int i = 1; i < m; ++i) samples.push_back(to * (static_cast<double>(i) / m));
    }
    from = to;
  }
  if (obstacles_ && options_.clearance > 0 && !samples.empty()) {
    std::vector<int> ignore;
    for (const auto& l : command_.contact_labels) {
      const int id = obstacles_->label_id(l);
      if (id >= 0) ignore.push_back(id);
    }
    for (const auto& p : samples) {
      const auto hit = obstacles_->nearest(options_.T_world_base * p, options_.clearance, ignore);
      if (hit && hit->distance < state_.clearance) {
        state_.clearance = hit->distance;
        state_.nearest_structure = obstacles_->label_name(hit->label);
      }
    }
    if (std::isfinite(state_.clearance)) {
      state_.collision_warning = true;
      if (options_.stop_on_collision) {
        const std::string who = state_.nearest_structure;
        const double d = state_.clearance;
        std::ostringstream why;
        why.precision(2);
        why << std::fixed << "the path passes " << d * 1e3 << " mm from " << who << " (clearance "
            << options_.clearance * 1e3 << " mm)";
        refuse(why.str());
        state_.collision_warning = true;
        state_.clearance = d;
        state_.nearest_structure = who;
      }
    }
  }
}

const RobotState& RobotSim::step() {
  const Eigen::Vector3d prev = RcmArm::forward(q_).translation();
  if (has_command_ && !refused_ && next_ < goals_.size()) {
    double v = options_.max_speed;
    if (command_.max_speed > 0) v = std::min(v, command_.max_speed);
    double budget = v * options_.dt;
    for (int attempt = 0; attempt < 8; ++attempt) {
      Eigen::Vector3d p = prev;
      std::size_t k = next_;
      double left = budget;
      while (k < goals_.size()) {
        const double d = (goals_[k] - p).norm();
        if (d <= left) {
          p = goals_[k];
          left -= d;
          ++k;
        } else {
          p += (goals_[k] - p) * (left / d);
          break;
        }
      }
      const Joints qn = k == goals_.size() ? goal_joints_.back() : RcmArm::inverse_unchecked(p, q_[3]);
      // Joint speeds: shorten the step until every joint is within its bound.
      double s = 1.0;
      for (int i = 0; i < 4; ++i) {
        const double dq = std::abs(qn[i] - q_[i]);
        if (dq > 0) s = std::min(s, options_.max_joint_speed[i] * options_.dt / dq);
      }
      if (s >= 1.0 - 1e-12) {
        q_ = qn;
        next_ = k;
        break;
      }
      budget *= s * 0.999;
    }
  }
  double target = gripper_;
  if (has_command_ && command_.gripper == GripperCommand::kOpen) target = 1.0;
  if (has_command_ && command_.gripper == GripperCommand::kClose) target = 0.0;
  const double rate = options_.dt / options_.gripper_time;
  if (std::abs(target - gripper_) <= rate * (1 + 1e-9))
    gripper_ = target;  // no round-off residue left for another step
  else
    gripper_ += target > gripper_ ? rate : -rate;
  time_ += options_.dt;
  fill_state(prev);
  return state_;
}

void RobotSim::fill_state(const Eigen::Vector3d& previous_tip) {
  state_.timestamp = time_;
  state_.T_base_tool = RcmArm::forward(q_);
  state_.T_world_tool = options_.T_world_base * state_.T_base_tool;
  state_.joints = q_;
  state_.gripper = gripper_;
  state_.speed = (state_.T_base_tool.translation() - previous_tip).norm() / options_.dt;
  state_.command_sequence = has_command_ ? command_.sequence : 0;
  state_.command_target = has_command_ ? command_.target : std::string();
  state_.has_goal = has_command_ && !command_.waypoints.empty();
  state_.goal_world = state_.has_goal ? command_.waypoints.back() : Eigen::Vector3d::Zero();
  const bool gripper_done = !has_command_ || command_.gripper == GripperCommand::kKeep ||
                            (command_.gripper == GripperCommand::kOpen && gripper_ >= 1.0) ||
                            (command_.gripper == GripperCommand::kClose && gripper_ <= 0.0);
  state_.reached = has_command_ && !refused_ && next_ >= goals_.size() && gripper_done;
}

}  // namespace mspipe::tasks
