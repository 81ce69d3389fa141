#include "observers.hpp"

#include <cmath>
#include <sstream>

namespace mspipe::tasks {

namespace {
std::string mm(double metres) {
  std::ostringstream s;
  s.precision(2);
  s << std::fixed << metres * 1e3 << " mm";
  return s.str();
}
}  // namespace

std::string RegistrationObserverOptions::validate() const {
  if (!(min_fitness >= 0 && min_fitness <= 1))
    return "min_fitness must be in [0, 1], got " + std::to_string(min_fitness);
  if (!(max_rmse > 0)) return "max_rmse must be > 0, got " + std::to_string(max_rmse);
  return {};
}

RegistrationObserver::RegistrationObserver(RegistrationObserverOptions options) : options_(options) {}

std::vector<TaskEvent> RegistrationObserver::observe(double t, double fitness, double rmse) {
  const bool fit_ok = options_.min_fitness <= 0 || (!std::isnan(fitness) && fitness >= options_.min_fitness);
  const bool rmse_ok = std::isnan(rmse) || rmse <= options_.max_rmse;
  std::ostringstream d;
  d << "fitness " << fitness << ", rmse " << rmse;
  return observe_verdict(t, fit_ok && rmse_ok, d.str());
}

std::vector<TaskEvent> RegistrationObserver::observe_verdict(double t, bool ok, const std::string& detail) {
  std::vector<TaskEvent> out;
  if (ok == registered_) return out;
  registered_ = ok;
  out.push_back({ok ? "target_registered" : "registration_lost", "", "observe_registration", t, detail});
  return out;
}

std::string TrackingObserverOptions::validate() const {
  if (lost_frames < 1) return "lost_frames must be >= 1, got " + std::to_string(lost_frames);
  if (regained_frames < 1) return "regained_frames must be >= 1, got " + std::to_string(regained_frames);
  return {};
}

TrackingObserver::TrackingObserver(TrackingObserverOptions options) : options_(options) {}

std::vector<TaskEvent> TrackingObserver::observe(double t, bool valid) {
  std::vector<TaskEvent> out;
  if (valid == !lost_) {
    run_ = 0;
    return out;
  }
  ++run_;
  if (run_ < (lost_ ? options_.regained_frames : options_.lost_frames)) return out;
  run_ = 0;
  lost_ = !lost_;
  out.push_back({lost_ ? "tracking_lost" : "tracking_regained", "", "observe_tracking", t,
                 lost_ ? "pose not valid" : "pose valid again"});
  return out;
}

std::string ObjectObserverOptions::validate() const {
  if (recognise_frames < 1) return "recognise_frames must be >= 1, got " + std::to_string(recognise_frames);
  if (lost_frames < 1) return "lost_frames must be >= 1, got " + std::to_string(lost_frames);
  if (!(lift > 0)) return "lift must be > 0 m, got " + std::to_string(lift);
  if (!(rest_speed > 0)) return "rest_speed must be > 0 m/s, got " + std::to_string(rest_speed);
  if (!(rest_time >= 0)) return "rest_time must be >= 0 s, got " + std::to_string(rest_time);
  if (!(up.norm() > 0)) return "up must be a non-zero vector";
  if (!(grasp_reach > 0)) return "grasp_reach must be > 0 m, got " + std::to_string(grasp_reach);
  return {};
}

ObjectObserver::ObjectObserver(ObjectObserverOptions options) : options_(options) { options_.up.normalize(); }

std::vector<TaskEvent> ObjectObserver::observe(const TrackedObject& object, const Eigen::Vector3d* tool_tip) {
  std::vector<TaskEvent> out;
  const double t = object.timestamp;
  auto emit = [&](const char* name, std::string detail) {
    out.push_back({name, object.name, "observe_object", t, std::move(detail)});
  };
  if (object.valid) {
    ++valid_run_;
    invalid_run_ = 0;
  } else {
    ++invalid_run_;
    valid_run_ = 0;
  }
  const double h = options_.up.dot(object.position);
  if (!recognised_ && valid_run_ >= options_.recognise_frames) {
    recognised_ = true;
    armed_ = true;
    lowest_ = h;
    resting_ = false;
    emit("object_recognised", "seen in " + std::to_string(valid_run_) + " frames");
  } else if (recognised_ && invalid_run_ >= options_.lost_frames) {
    recognised_ = false;
    has_last_ = false;
    emit("object_lost", "not seen in " + std::to_string(invalid_run_) + " frames");
    if (at_tool_) {
      at_tool_ = false;
      emit("object_left_tool", "object lost");
    }
  }
  if (!recognised_ || !object.valid) return out;

  double speed = object.velocity.norm();
  if (has_last_ && t > last_t_) speed = (object.position - last_p_).norm() / (t - last_t_);
  if (armed_) {
    lowest_ = std::min(lowest_, h);
    if (h - lowest_ >= options_.lift) {
      emit("object_lifted", "rose " + mm(h - lowest_));
      armed_ = false;
      resting_ = false;
    }
  } else if (speed < options_.rest_speed) {
    if (!resting_) {
      resting_ = true;
      rest_since_ = t;
    }
    if (t - rest_since_ >= options_.rest_time) {
      armed_ = true;
      lowest_ = h;
    }
  } else {
    resting_ = false;
  }
  if (tool_tip) {
    const double d = (object.position - *tool_tip).norm();
    if (!at_tool_ && d <= options_.grasp_reach) {
      at_tool_ = true;
      emit("object_at_tool", "distance " + mm(d));
    } else if (at_tool_ && d > 1.5 * options_.grasp_reach) {
      at_tool_ = false;
      emit("object_left_tool", "distance " + mm(d));
    }
  }
  has_last_ = true;
  last_t_ = t;
  last_p_ = object.position;
  return out;
}

std::string ToolObserverOptions::validate() const {
  if (!(tolerance > 0)) return "tolerance must be > 0 m, got " + std::to_string(tolerance);
  if (!(open_threshold > closed_threshold && open_threshold <= 1 && closed_threshold >= 0))
    return "need 0 <= closed_threshold < open_threshold <= 1, got " + std::to_string(closed_threshold) + " and " +
           std::to_string(open_threshold);
  return {};
}

ToolObserver::ToolObserver(ToolObserverOptions options) : options_(options) {}

std::vector<TaskEvent> ToolObserver::observe(const RobotState& s) {
  std::vector<TaskEvent> out;
  const double t = s.timestamp;
  const std::uint64_t seq = s.command_sequence;
  if (seq != 0) {
    if (s.unreachable && unreachable_sent_ != seq) {
      unreachable_sent_ = seq;
      out.push_back({"target_not_reachable", s.command_target, "observe_tool", t, s.unreachable_reason});
    }
    if (s.collision_warning && collision_sent_ != seq) {
      collision_sent_ = seq;
      out.push_back({"collision_warning", s.nearest_structure, "observe_tool", t,
                     "path within " + mm(s.clearance) + " of " + s.nearest_structure});
    }
    if (s.has_goal && s.reached && !s.unreachable && at_target_sent_ != seq) {
      const double d = (s.T_world_tool.translation() - s.goal_world).norm();
      if (d <= options_.tolerance) {
        at_target_sent_ = seq;
        out.push_back({"tool_at_target", s.command_target, "observe_tool", t, "distance " + mm(d)});
      }
    }
  }
  const int cls = s.gripper >= options_.open_threshold ? 1 : s.gripper <= options_.closed_threshold ? 0 : 2;
  if (cls != 2 && cls != gripper_) {
    gripper_ = cls;
    std::ostringstream d;
    d << "opening " << s.gripper;
    out.push_back({cls == 1 ? "gripper_open" : "gripper_closed", "", "observe_tool", t, d.str()});
  }
  return out;
}

}  // namespace mspipe::tasks
