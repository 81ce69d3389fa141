#include "script.hpp"

#include <algorithm>
#include <sstream>

#include "mspipe/error.hpp"

namespace mspipe::tasks {

namespace {
bool inside(const std::vector<std::pair<double, double>>& intervals, double t) {
  for (const auto& [a, b] : intervals)
    if (t >= a && t < b) return true;
  return false;
}
}  // namespace

std::vector<ScriptedEvent> Script::parse_events(const std::vector<std::string>& lines) {
  std::vector<ScriptedEvent> out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::istringstream in(lines[i]);
    ScriptedEvent e;
    std::string extra;
    if (!(in >> e.time) || !(in >> e.name) || ((in >> e.subject) && (in >> extra)))
      throw ConfigError("events[" + std::to_string(i) + "] = '" + lines[i] +
                        "': expected 'TIME EVENT [SUBJECT]', e.g. '12.5 reset_by_surgeon'");
    out.push_back(e);
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.time < b.time; });
  return out;
}

std::string Script::validate() const {
  for (std::size_t i = 1; i < object_keyframes.size(); ++i)
    if (!(object_keyframes[i].time > object_keyframes[i - 1].time))
      return "object keyframe times must increase: keyframe " + std::to_string(i) + " at " +
             std::to_string(object_keyframes[i].time) + " s follows one at " +
             std::to_string(object_keyframes[i - 1].time) + " s";
  if (!object_name.empty() && object_keyframes.empty()) return "object '" + object_name + "' has no keyframes";
  for (const auto& [a, b] : object_visible)
    if (!(b > a)) return "visible interval [" + std::to_string(a) + ", " + std::to_string(b) + ") is empty";
  for (const auto& [a, b] : tracking_lost)
    if (!(b > a)) return "tracking-lost interval [" + std::to_string(a) + ", " + std::to_string(b) + ") is empty";
  if (!(fitness >= 0 && fitness <= 1)) return "fitness must be in [0, 1], got " + std::to_string(fitness);
  return {};
}

std::vector<TaskEvent> Script::events_between(double from, double to) const {
  std::vector<TaskEvent> out;
  for (const auto& e : events)
    if (e.time >= from && e.time < to) out.push_back({e.name, e.subject, "script", e.time, "scripted"});
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.time < b.time; });
  return out;
}

TargetPoints Script::targets_at(double t) const {
  TargetPoints p;
  p.timestamp = t;
  if (t >= targets_from) {
    p.points = targets;
    p.fitness = fitness;
  } else {
    p.fitness = 0.0;
  }
  return p;
}

TrackedObject Script::object_at(double t) const {
  TrackedObject o;
  o.timestamp = t;
  o.name = object_name;
  if (object_keyframes.empty()) return o;
  o.valid = object_visible.empty() || inside(object_visible, t);
  const auto& k = object_keyframes;
  if (t <= k.front().time) {
    o.position = k.front().position;
  } else if (t >= k.back().time) {
    o.position = k.back().position;
  } else {
    std::size_t i = 1;
    while (k[i].time < t) ++i;
    const double u = (t - k[i - 1].time) / (k[i].time - k[i - 1].time);
    o.position = k[i - 1].position + u * (k[i].position - k[i - 1].position);
    o.velocity = (k[i].position - k[i - 1].position) / (k[i].time - k[i - 1].time);
  }
  o.confidence = o.valid ? 1.0 : 0.0;
  return o;
}

bool Script::pose_valid_at(double t) const { return !inside(tracking_lost, t); }

}  // namespace mspipe::tasks
