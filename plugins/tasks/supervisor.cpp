#include "supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mspipe/error.hpp"
#include "observer_events.hpp"

namespace mspipe::tasks {

const char* to_string(Outcome outcome) {
  switch (outcome) {
    case Outcome::kRunning:
      return "running";
    case Outcome::kSuccess:
      return "success";
    case Outcome::kFailure:
      return "failure";
  }
  return "running";
}

std::string SupervisorOptions::validate() const {
  if (max_chain < 1) return "max_chain must be >= 1, got " + std::to_string(max_chain);
  return {};
}

Supervisor::Supervisor(std::shared_ptr<const Procedure> procedure, SupervisorOptions options)
    : procedure_(std::move(procedure)), options_(options) {
  if (!procedure_) throw UsageError("Supervisor: no procedure");
  if (auto problem = options_.validate(); !problem.empty()) throw UsageError("Supervisor: " + problem);
}

std::vector<std::string> Supervisor::matching_triggers(const TaskEvent& event) const {
  std::vector<std::string> out;
  for (const auto& t : procedure_->triggers)
    if (t.event == event.name && (t.subject.empty() || t.subject == event.subject)) out.push_back(t.name);
  return out;
}

namespace {
StatePath prefix(const StatePath& p, std::size_t n) { return StatePath(p.begin(), p.begin() + static_cast<long>(n)); }
bool is_prefix(const StatePath& a, const StatePath& of) {
  return a.size() <= of.size() && std::equal(a.begin(), a.end(), of.begin());
}
bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}
}  // namespace

// The composite state at depth `depth` (its path is current_[0, depth)) is
// complete when its current child is final and, if composite, complete too.
bool Supervisor::complete(std::size_t depth) const {
  if (depth >= current_.size()) return false;
  const State& machine = state_at(*procedure_, prefix(current_, depth));
  const State& child = machine.children[static_cast<std::size_t>(current_[depth])];
  if (!machine.is_final(child.name)) return false;
  return !child.composite() || complete(depth + 1);
}

void Supervisor::start(double t) {
  if (started_) throw UsageError("Supervisor::start called twice");
  started_ = true;
  now_ = start_time_ = t;
  enter({});
  TaskEvent cause{"start", "", "supervisor", t, ""};
  record("", "start", "", cause, false);
  chain_ = 0;
  settle(cause);
}

void Supervisor::enter(const StatePath& target) {
  StatePath path = target;
  while (state_at(*procedure_, path).composite()) {
    const State& s = state_at(*procedure_, path);
    path.push_back(s.child_index(s.initial));
  }
  current_ = path;
  ++entries_;
  entered_at_ = now_;
  timer_fired_ = false;
  for (std::size_t n = 1; n <= current_.size(); ++n)
    first_entry_.emplace(path_name(*procedure_, prefix(current_, n)), now_);
}

void Supervisor::record(const std::string& from, const std::string& kind, const std::string& trigger,
                        const TaskEvent& cause, bool held) {
  TransitionRecord r;
  r.time = now_;
  r.from = from;
  r.to = current_name();
  r.kind = kind;
  r.trigger = trigger;
  r.event = cause.name;
  r.subject = cause.subject;
  r.source = cause.source;
  r.detail = cause.detail;
  r.held = held;
  log_.push_back(std::move(r));
}

bool Supervisor::try_fire(const TaskEvent& cause, bool held) {
  const std::vector<std::string> triggers = matching_triggers(cause);
  if (triggers.empty()) return false;
  // Innermost machine first: the action, then the phase, then the procedure.
  for (std::size_t d = current_.size(); d-- > 0;) {
    const StatePath base = prefix(current_, d);
    const State& machine = state_at(*procedure_, base);
    const State& child = machine.children[static_cast<std::size_t>(current_[d])];
    // Resets preempt transitions of the same machine.
    for (const Reset& r : machine.resets) {
      if (!contains(triggers, r.trigger)) continue;
      bool from = r.from.empty();
      for (const auto& f : r.from) {
        const auto p = resolve_path(*procedure_, base, f);
        from |= p && is_prefix(*p, current_);
      }
      if (!from) continue;
      const auto target = resolve_path(*procedure_, base, r.to);
      if (!target) continue;  // validated: cannot happen
      const std::string was = current_name();
      enter(*target);
      ++resets_;
      record(was, "reset", r.trigger, cause, held);
      return true;
    }
    for (const Transition& t : machine.transitions) {
      if (t.completion() || t.from != child.name || !contains(triggers, t.trigger)) continue;
      if (child.composite() && !complete(d + 1)) continue;
      StatePath target = base;
      target.push_back(machine.child_index(t.to));
      const std::string was = current_name();
      enter(target);
      ++transitions_;
      record(was, "transition", t.trigger, cause, held);
      return true;
    }
  }
  return false;
}

bool Supervisor::check_end(const TaskEvent& cause) {
  for (std::size_t d = 0; d < current_.size(); ++d) {
    const State& machine = state_at(*procedure_, prefix(current_, d));
    if (machine.is_failure(machine.children[static_cast<std::size_t>(current_[d])].name)) {
      outcome_ = Outcome::kFailure;
      break;
    }
  }
  if (outcome_ == Outcome::kRunning && complete(0)) outcome_ = Outcome::kSuccess;
  if (outcome_ == Outcome::kRunning) return false;
  finish_time_ = now_;
  record(current_name(), "end", "", cause, false);
  log_.back().detail = std::string("outcome ") + to_string(outcome_);
  return true;
}

void Supervisor::settle(const TaskEvent& cause) {
  while (true) {
    if (check_end(cause)) return;
    bool fired = false;
    for (std::size_t d = current_.size(); d-- > 0 && !fired;) {
      const StatePath base = prefix(current_, d);
      const State& machine = state_at(*procedure_, base);
      const State& child = machine.children[static_cast<std::size_t>(current_[d])];
      if (!child.composite() || !complete(d + 1)) continue;
      for (const Transition& t : machine.transitions) {
        if (!t.completion() || t.from != child.name) continue;
        StatePath target = base;
        target.push_back(machine.child_index(t.to));
        const std::string was = current_name();
        enter(target);
        ++transitions_;
        TaskEvent done = cause;
        done.detail = std::string(to_string(child.level)) + " '" + child.name + "' completed";
        record(was, "completion", kDoneTrigger, done, false);
        fired = true;
        break;
      }
    }
    for (std::size_t i = 0; i < held_.size() && !fired; ++i) {
      const TaskEvent h = held_[i];
      if (!try_fire(h, true)) continue;
      const EventInfo* info = find_event(h.name);
      if (info && info->hold == EventHold::kUntilUsed) held_.erase(held_.begin() + static_cast<long>(i));
      fired = true;
    }
    if (!fired) return;
    if (++chain_ > options_.max_chain) {
      const TransitionRecord& last = log_.back();
      std::ostringstream msg;
      msg << "procedure '" << procedure_->name << "' loops: more than " << options_.max_chain
          << " transitions at t = " << now_ << " s (last: " << last.from << " -> " << last.to << " on '" << last.trigger
          << "'); a reset or transition on a condition returns into a state that the condition "
          << "leaves again";
      throw Error(msg.str());
    }
  }
}

bool Supervisor::handle(const TaskEvent& event) {
  if (!started_ || finished()) return false;
  chain_ = 0;
  now_ = std::max(now_, event.time);
  const EventInfo* info = find_event(event.name);
  const EventHold hold = info ? info->hold : EventHold::kNone;
  auto drop = [&](const std::string& name) {
    held_.erase(std::remove_if(held_.begin(), held_.end(),
                               [&](const TaskEvent& h) { return h.name == name && h.subject == event.subject; }),
                held_.end());
  };
  if (hold == EventHold::kCondition) {
    drop(info->negation);
    drop(event.name);
    held_.push_back(event);
  }
  const bool fired = try_fire(event, false);
  if (!fired && hold == EventHold::kUntilUsed) {
    drop(event.name);
    held_.push_back(event);
  }
  if (fired) settle(event);
  return fired;
}

void Supervisor::advance(double t) {
  if (!started_ || finished()) return;
  now_ = std::max(now_, t);
  const State& s = current_state();
  if (s.surgeme.duration_s > 0 && !timer_fired_ && now_ - entered_at_ >= s.surgeme.duration_s - 1e-9) {
    timer_fired_ = true;
    std::ostringstream detail;
    detail << "after " << s.surgeme.duration_s << " s";
    chain_ = 0;
    TaskEvent e{"surgeme_elapsed", s.name, "supervisor timer", now_, detail.str()};
    if (try_fire(e, false)) settle(e);
  }
}

namespace {
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}
}  // namespace

std::string transitions_csv(const std::vector<TransitionRecord>& log) {
  std::ostringstream out;
  out.precision(6);
  out << std::fixed;
  out << "time_s,from,to,kind,trigger,event,subject,source,held,detail\n";
  for (const auto& r : log) {
    out << r.time << ',' << csv_field(r.from) << ',' << csv_field(r.to) << ',' << r.kind << ',' << csv_field(r.trigger)
        << ',' << csv_field(r.event) << ',' << csv_field(r.subject) << ',' << csv_field(r.source) << ','
        << (r.held ? 1 : 0) << ',' << csv_field(r.detail) << '\n';
  }
  return out.str();
}

}  // namespace mspipe::tasks
