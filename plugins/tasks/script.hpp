// A scripted scenario: what perception and the surgeon would report over
// time, for running procedures without a camera (tests, canned pipelines).
// Everything is a function of time, so a script is deterministic.
//
//   events:    "TIME EVENT [SUBJECT]" lines, e.g. "12.5 reset_by_surgeon"
//   targets:   named points (world), known from `targets_from` on
//   object:    a tracked object moving through keyframes (t, x, y, z), linear
//              in between, held at the ends, visible in given intervals
//   tracking:  intervals in which the camera pose is not valid
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mspipe/payloads/task.hpp"
#include "mspipe/payloads/tracked_object.hpp"

namespace mspipe::tasks {

struct ScriptedEvent {
  double time = 0.0;
  std::string name, subject;
};

struct ObjectKeyframe {
  double time = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< world, m
};

struct Script {
  std::vector<ScriptedEvent> events;  ///< sorted by time on use
  std::vector<TargetPoint> targets;   ///< world, m
  double targets_from = 0.0;          ///< s
  double fitness = 1.0;               ///< of the scripted registration from targets_from on (0 before)
  std::string object_name;            ///< empty: no object
  std::vector<ObjectKeyframe> object_keyframes;
  std::vector<std::pair<double, double>> object_visible;  ///< [from, to) intervals; empty: always
  std::vector<std::pair<double, double>> tracking_lost;   ///< [from, to) intervals without a valid pose

  /// Parses "TIME EVENT [SUBJECT]" lines; the error names the line and what is wrong.
  static std::vector<ScriptedEvent> parse_events(const std::vector<std::string>& lines);
  std::string validate() const;

  /// The events with time in [from, to).
  std::vector<TaskEvent> events_between(double from, double to) const;
  /// The targets at time t (no points before targets_from).
  TargetPoints targets_at(double t) const;
  /// The object at time t (valid inside the visible intervals).
  TrackedObject object_at(double t) const;
  bool pose_valid_at(double t) const;
};

}  // namespace mspipe::tasks
