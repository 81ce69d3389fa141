// The supervisor (thesis section 4.2): runs a procedure's hierarchical state
// machine on the observers' events and logs every transition with its time
// and cause. Deterministic: the same events at the same times give the same
// log. The dispatcher (dispatcher.hpp) turns its current surgeme into robot
// commands.
//
//   Supervisor s(procedure);
//   s.start(t0);                       // enters the initial phase, action, surgeme
//   s.advance(t);                      // timers (duration_s -> surgeme_elapsed)
//   s.handle(event);                   // a trigger: fires the innermost matching transition or reset
//   s.current_name();                  // "phase/action/state"
//   s.outcome();                       // running, success, failure
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mspipe/payloads/task.hpp"
#include "procedure.hpp"

namespace mspipe::tasks {

/// One line of the transition log.
struct TransitionRecord {
  double time = 0.0;
  std::string from;  ///< "phase/action/state"; empty for the start
  std::string to;
  /// start, transition, completion (on: done), reset, end (the procedure ended in `to`)
  std::string kind;
  std::string trigger;  ///< the procedure's trigger name ("done" for completions)
  std::string event;    ///< the observer event that caused it
  std::string subject;
  std::string source;
  std::string detail;
  bool held = false;  ///< fired by a condition that was already true when the state was entered
};

enum class Outcome { kRunning, kSuccess, kFailure };
const char* to_string(Outcome outcome);

struct SupervisorOptions {
  /// Transitions one instant may chain (held conditions, completions) before
  /// the procedure is declared to loop.
  int max_chain = 64;
  std::string validate() const;
};

class Supervisor {
 public:
  explicit Supervisor(std::shared_ptr<const Procedure> procedure, SupervisorOptions options = {});

  /// Enters the initial states at time t. Once only.
  void start(double t);
  bool started() const { return started_; }
  /// Moves the clock to t (never backwards) and fires due timers.
  void advance(double t);
  /// Offers one event at the current time. Returns whether it fired anything.
  /// Throws mspipe::Error when the procedure chains more than max_chain
  /// transitions in one instant (a loop of conditions).
  bool handle(const TaskEvent& event);

  const Procedure& procedure() const { return *procedure_; }
  const StatePath& current() const { return current_; }
  std::string current_name() const { return path_name(*procedure_, current_); }
  /// The current surgeme state.
  const State& current_state() const { return state_at(*procedure_, current_); }
  /// Counts surgeme entries (re-entering the same state counts): the command sequence.
  std::uint64_t entries() const { return entries_; }
  double entered_at() const { return entered_at_; }
  double now() const { return now_; }

  Outcome outcome() const { return outcome_; }
  bool finished() const { return outcome_ != Outcome::kRunning; }
  double start_time() const { return start_time_; }
  double finish_time() const { return finish_time_; }

  const std::vector<TransitionRecord>& log() const { return log_; }
  int transition_count() const { return transitions_; }
  int reset_count() const { return resets_; }
  /// Time of the first entry of every state entered so far, by path name.
  const std::map<std::string, double>& first_entries() const { return first_entry_; }
  /// The trigger names `event` matches.
  std::vector<std::string> matching_triggers(const TaskEvent& event) const;

 private:
  bool complete(std::size_t depth) const;
  bool try_fire(const TaskEvent& cause, bool held);
  void enter(const StatePath& target);
  void record(const std::string& from, const std::string& kind, const std::string& trigger, const TaskEvent& cause,
              bool held);
  void settle(const TaskEvent& cause);
  bool check_end(const TaskEvent& cause);

  std::shared_ptr<const Procedure> procedure_;
  SupervisorOptions options_;
  bool started_ = false;
  StatePath current_;
  std::uint64_t entries_ = 0;
  double entered_at_ = 0.0;
  bool timer_fired_ = false;
  double now_ = 0.0;
  double start_time_ = 0.0, finish_time_ = 0.0;
  Outcome outcome_ = Outcome::kRunning;
  std::vector<TransitionRecord> log_;
  int transitions_ = 0, resets_ = 0;
  int chain_ = 0;
  std::map<std::string, double> first_entry_;
  std::vector<TaskEvent> held_;  ///< conditions that hold and events kept until used, in arrival order
};

/// The log as CSV: time_s,from,to,kind,trigger,event,subject,source,held,detail.
std::string transitions_csv(const std::vector<TransitionRecord>& log);

}  // namespace mspipe::tasks
