#include "procedure.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "mspipe/params.hpp"
#include "mspipe/runtime/yaml_checks.hpp"
#include "observer_events.hpp"

namespace mspipe::tasks {

namespace fs = std::filesystem;

const char* to_string(Level level) {
  switch (level) {
    case Level::kProcedure:
      return "procedure";
    case Level::kPhase:
      return "phase";
    case Level::kAction:
      return "action";
    case Level::kSurgeme:
      return "state";
  }
  return "state";
}

const std::vector<std::string>& surgeme_types() {
  static const std::vector<std::string> types = {"move_to", "follow", "hold", "open_gripper", "close_gripper"};
  return types;
}

int State::child_index(const std::string& child) const {
  for (std::size_t i = 0; i < children.size(); ++i)
    if (children[i].name == child) return static_cast<int>(i);
  return -1;
}
bool State::is_final(const std::string& child) const {
  return std::find(final_states.begin(), final_states.end(), child) != final_states.end();
}
bool State::is_failure(const std::string& child) const {
  return std::find(failure_states.begin(), failure_states.end(), child) != failure_states.end();
}

const TriggerDef* Procedure::trigger(const std::string& n) const {
  for (const auto& t : triggers)
    if (t.name == n) return &t;
  return nullptr;
}
const TargetDef* Procedure::target(const std::string& n) const {
  for (const auto& t : targets)
    if (t.name == n) return &t;
  return nullptr;
}

const State& state_at(const Procedure& p, const StatePath& path) {
  const State* s = &p.root;
  for (int i : path) s = &s->children.at(static_cast<std::size_t>(i));
  return *s;
}

std::string path_name(const Procedure& p, const StatePath& path) {
  std::string out;
  const State* s = &p.root;
  for (int i : path) {
    s = &s->children.at(static_cast<std::size_t>(i));
    out += (out.empty() ? "" : "/") + s->name;
  }
  return out;
}

std::optional<StatePath> resolve_path(const Procedure& p, const StatePath& base, const std::string& relative) {
  StatePath out = base;
  const State* s = &state_at(p, base);
  std::size_t pos = 0;
  while (pos <= relative.size()) {
    const std::size_t slash = relative.find('/', pos);
    const std::string part = relative.substr(pos, slash == std::string::npos ? std::string::npos : slash - pos);
    const int i = s->child_index(part);
    if (i < 0) return std::nullopt;
    out.push_back(i);
    s = &s->children[static_cast<std::size_t>(i)];
    if (slash == std::string::npos) break;
    pos = slash + 1;
  }
  return out;
}

namespace {

SourceLocation at(const YAML::Mark& m) { return yaml_location(m); }
SourceLocation at(const YAML::Node& n) { return yaml_location(n); }

const char* kind_name(const YAML::Node& n) { return yaml_kind_name(n); }

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

bool is_name(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; });
}

const char* children_key(Level level) {
  switch (level) {
    case Level::kProcedure:
      return "phases";
    case Level::kPhase:
      return "actions";
    default:
      return "states";
  }
}

Level child_level(Level level) {
  switch (level) {
    case Level::kProcedure:
      return Level::kPhase;
    case Level::kPhase:
      return Level::kAction;
    default:
      return Level::kSurgeme;
  }
}

// Keys a surgeme state may have, per type.
const std::map<std::string, std::vector<std::string>>& surgeme_keys() {
  static const std::map<std::string, std::vector<std::string>> keys = {
      {"move_to", {"surgeme", "help", "duration_s", "target", "offset_mm", "via", "speed_mm_s", "track", "contact"}},
      {"follow", {"surgeme", "help", "duration_s", "target", "offset_mm", "speed_mm_s", "contact"}},
      {"hold", {"surgeme", "help", "duration_s"}},
      {"open_gripper", {"surgeme", "help", "duration_s"}},
      {"close_gripper", {"surgeme", "help", "duration_s"}},
  };
  return keys;
}

std::vector<std::string> all_surgeme_keys() {
  std::set<std::string> all;
  for (const auto& [type, keys] : surgeme_keys()) all.insert(keys.begin(), keys.end());
  return {all.begin(), all.end()};
}

class Parser {
 public:
  Parser(std::string file, Diagnostics& diags, const ProcedureCheckOptions& options)
      : file_(std::move(file)), diags_(diags), options_(options) {
    known_events_ = observer_event_names();
    known_events_.insert(known_events_.end(), options_.extra_events.begin(), options_.extra_events.end());
  }

  std::optional<Procedure> parse(const std::string& text) {
    const std::size_t errors_before = diags_.error_count();
    if (const SourceLocation hang = yaml_parser_hang_at(text); hang.line > 0) {
      error(hang, "a ',' here is not YAML (a list item separator outside a list)");
      return std::nullopt;
    }
    if (const SourceLocation quoted = yaml_quoted_root_at(text); quoted.line > 0) {
      error(quoted, "the top level is a quoted text, not keys and values");
      return std::nullopt;
    }
    YAML::Node root;
    try {
      std::vector<YAML::Node> docs = YAML::LoadAll(text);
      if (docs.size() > 1) {
        error(at(docs[1]), "a procedure file holds one YAML document; remove the '---'");
        return std::nullopt;
      }
      if (!docs.empty()) root = docs[0];
    } catch (const YAML::ParserException& e) {
      error(at(e.mark), "YAML syntax: " + e.msg);
      return std::nullopt;
    }
    if (!check_yaml_structure(root, file_, diags_, "name")) return std::nullopt;
    if (!root.IsMap()) {
      error(root.IsDefined() && !root.IsNull() ? at(root) : SourceLocation{1, 1},
            "a procedure file is a map with 'mspipe_procedure', 'triggers', 'targets' and 'procedure'");
      return std::nullopt;
    }
    check_keys(root, {"mspipe_procedure", "name", "description", "triggers", "targets", "procedure"}, "top-level key");
    const YAML::Node version = root["mspipe_procedure"];
    if (!version) {
      error({1, 1}, "missing 'mspipe_procedure: " + std::to_string(kProcedureFormatVersion) +
                        "' (the procedure format version)");
    } else if (!version.IsScalar() || version.Scalar() != std::to_string(kProcedureFormatVersion)) {
      error(at(version), "unsupported procedure format version '" + scalar_text(version) +
                             "': this mspipe reads version " + std::to_string(kProcedureFormatVersion));
    }
    proc_.file = file_;
    proc_.name = fs::path(file_).stem().string();
    if (auto n = root["name"]) {
      if (auto s = text_of(n, "'name'")) proc_.name = *s;
    }
    if (auto d = root["description"]) {
      if (auto s = text_of(d, "'description'")) proc_.description = *s;
    }
    parse_triggers(root["triggers"]);
    parse_targets(root["targets"]);
    proc_.root.name = proc_.name;
    proc_.root.level = Level::kProcedure;
    const YAML::Node machine = root["procedure"];
    if (!machine) {
      error({1, 1}, "missing 'procedure' (the machine of phases)");
    } else {
      proc_.root.location = at(machine);
      parse_composite(machine, proc_.root);
    }
    if (machine && machine.IsMap()) {
      // Semantic checks run on whatever parsed, so that every problem shows in one pass.
      check_machine(proc_.root, {});
      check_reachable();
      check_usage();
    }
    if (diags_.error_count() != errors_before) return std::nullopt;
    return std::move(proc_);
  }

 private:
  void error(SourceLocation loc, std::string message) { diags_.error(file_, loc, std::move(message)); }
  void warning(SourceLocation loc, std::string message) { diags_.warning(file_, loc, std::move(message)); }

  static std::string scalar_text(const YAML::Node& n) {
    if (n.IsScalar()) return n.Scalar();
    YAML::Emitter e;
    e << YAML::Flow << n;
    return e.c_str();
  }

  void check_keys(const YAML::Node& map, const std::vector<std::string>& allowed, const std::string& what) {
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string key = scalar_text(it->first);
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        error(at(it->first), "unknown " + what + " '" + key + "'" + did_you_mean(key, allowed) +
                                 "; expected one of: " + join(allowed));
    }
  }

  std::optional<std::string> text_of(const YAML::Node& n, const std::string& what) {
    if (n.IsScalar()) return n.Scalar();
    if (n.IsNull()) return std::string();
    error(at(n), what + " must be text, got " + kind_name(n));
    return std::nullopt;
  }

  std::optional<std::string> name_of(const YAML::Node& n, const std::string& what) {
    if (!n.IsScalar() || n.Scalar().empty()) {
      error(at(n), what + " must be a name, got " + (n.IsScalar() ? std::string("nothing") : kind_name(n)));
      return std::nullopt;
    }
    return n.Scalar();
  }

  std::optional<double> number(const YAML::Node& n, const std::string& what) {
    if (n.IsScalar())
      if (const auto v = parse_param_scalar(ParamType::kReal, n.Scalar())) return std::get<double>(*v);
    error(at(n), what + " must be a number, got '" + scalar_text(n) + "'");
    return std::nullopt;
  }

  std::optional<bool> boolean(const YAML::Node& n, const std::string& what) {
    if (n.IsScalar())
      if (const auto v = parse_param_scalar(ParamType::kBool, n.Scalar())) return std::get<bool>(*v);
    error(at(n), what + " must be true or false, got '" + scalar_text(n) + "'");
    return std::nullopt;
  }

  // [x, y, z] in millimetres, returned in metres.
  std::optional<Eigen::Vector3d> vector_mm(const YAML::Node& n, const std::string& what) {
    if (!n.IsSequence() || n.size() != 3) {
      error(at(n), what + " must be a list of 3 numbers [x, y, z] in mm, got '" + scalar_text(n) + "'");
      return std::nullopt;
    }
    Eigen::Vector3d v;
    for (std::size_t i = 0; i < 3; ++i) {
      auto x = number(n[i], what + "[" + std::to_string(i) + "]");
      if (!x) return std::nullopt;
      v[static_cast<int>(i)] = *x * 1e-3;
    }
    return v;
  }

  // A name or a list of names.
  std::vector<std::string> names_of(const YAML::Node& n, const std::string& what, std::vector<SourceLocation>* locs) {
    std::vector<std::string> out;
    auto add = [&](const YAML::Node& item) {
      if (auto s = name_of(item, what)) {
        out.push_back(*s);
        if (locs) locs->push_back(at(item));
      }
    };
    if (n.IsSequence()) {
      for (const auto& item : n) add(item);
    } else if (n.IsScalar()) {
      add(n);
    } else if (!n.IsNull()) {
      error(at(n), what + " must be a name or a list of names, got " + kind_name(n));
    }
    return out;
  }

  void parse_triggers(const YAML::Node& node) {
    if (!node || node.IsNull()) return;
    if (!node.IsMap()) {
      error(at(node), "'triggers' must be a map of name: {event: EVENT, subject: NAME, help: TEXT}");
      return;
    }
    for (auto it = node.begin(); it != node.end(); ++it) {
      TriggerDef t;
      t.name = scalar_text(it->first);
      t.location = at(it->first);
      if (!is_name(t.name)) {
        error(t.location, "trigger name '" + t.name + "' must be letters, digits, '_' and '-'");
        continue;
      }
      if (t.name == kDoneTrigger) {
        error(t.location, "'done' is reserved for completion transitions; choose another trigger name");
        continue;
      }
      const YAML::Node def = it->second;
      YAML::Node event;
      if (def.IsScalar()) {
        event = def;  // shorthand: t1: tool_at_target
      } else if (def.IsMap()) {
        check_keys(def, {"event", "subject", "help"}, "key of trigger '" + t.name + "'");
        event = def["event"];
        if (!event) error(t.location, "trigger '" + t.name + "' needs 'event' (the observer event it stands for)");
        if (auto s = def["subject"]) {
          if (auto v = name_of(s, "the subject of trigger '" + t.name + "'")) t.subject = *v;
        }
        if (auto h = def["help"]) {
          if (auto v = text_of(h, "'help'")) t.help = *v;
        }
      } else {
        error(at(def), "trigger '" + t.name + "' must be an event name or {event: EVENT, subject: NAME, help: TEXT}");
        continue;
      }
      if (event) {
        if (auto v = name_of(event, "the event of trigger '" + t.name + "'")) {
          t.event = *v;
          if (std::find(known_events_.begin(), known_events_.end(), t.event) == known_events_.end())
            error(at(event), "trigger '" + t.name + "' binds event '" + t.event + "', which no observer produces" +
                                 did_you_mean(t.event, known_events_) + "; known events: " + join(known_events_));
        }
      }
      trigger_subject_locations_[t.name] = def.IsMap() && def["subject"] ? at(def["subject"]) : t.location;
      proc_.triggers.push_back(std::move(t));
    }
  }

  void parse_targets(const YAML::Node& node) {
    if (!node || node.IsNull()) return;
    if (!node.IsMap()) {
      error(at(node), "'targets' must be a map of name: {position_mm: [x, y, z]} or {from: targets|object}");
      return;
    }
    for (auto it = node.begin(); it != node.end(); ++it) {
      TargetDef t;
      t.name = scalar_text(it->first);
      t.location = at(it->first);
      if (!is_name(t.name)) {
        error(t.location, "target name '" + t.name + "' must be letters, digits, '_' and '-'");
        continue;
      }
      const YAML::Node def = it->second;
      if (!def.IsMap()) {
        error(at(def), "target '" + t.name + "' must be {position_mm: [x, y, z]} or {from: targets|object}");
        continue;
      }
      check_keys(def, {"position_mm", "from", "label", "help"}, "key of target '" + t.name + "'");
      const YAML::Node from = def["from"];
      const YAML::Node position = def["position_mm"];
      std::string source = position ? "fixed" : "";
      if (from) {
        if (auto s = name_of(from, "'from' of target '" + t.name + "'")) source = *s;
      }
      const std::vector<std::string> sources = {"fixed", "targets", "object"};
      if (source.empty()) {
        error(t.location, "target '" + t.name + "' needs 'position_mm' (a fixed point) or 'from: targets|object'");
        continue;
      }
      if (std::find(sources.begin(), sources.end(), source) == sources.end()) {
        error(at(from), "unknown target source '" + source + "'" + did_you_mean(source, sources) +
                            "; expected one of: fixed, targets (the TargetPoints input), object (the TrackedObject "
                            "input)");
        continue;
      }
      t.source = source == "fixed"     ? TargetDef::Source::kFixed
                 : source == "targets" ? TargetDef::Source::kTargets
                                       : TargetDef::Source::kObject;
      if (t.source == TargetDef::Source::kFixed) {
        if (!position) {
          error(t.location, "fixed target '" + t.name + "' needs 'position_mm: [x, y, z]' (world frame)");
        } else if (auto v = vector_mm(position, "'position_mm' of target '" + t.name + "'")) {
          t.position = *v;
        }
      } else if (position) {
        error(at(position), "target '" + t.name + "' comes from the " + source +
                                " input: 'position_mm' applies to fixed targets only");
      }
      if (auto l = def["label"]) {
        if (auto v = name_of(l, "'label' of target '" + t.name + "'")) t.label = *v;
      }
      if (auto h = def["help"]) {
        if (auto v = text_of(h, "'help'")) t.help = *v;
      }
      proc_.targets.push_back(std::move(t));
    }
  }

  std::vector<std::string> trigger_names() const {
    std::vector<std::string> names;
    for (const auto& t : proc_.triggers) names.push_back(t.name);
    return names;
  }
  std::vector<std::string> target_names() const {
    std::vector<std::string> names;
    for (const auto& t : proc_.targets) names.push_back(t.name);
    return names;
  }

  // A procedure, phase or action: its machine of children.
  void parse_composite(const YAML::Node& node, State& s) {
    const std::string what = std::string(to_string(s.level)) + " '" + s.name + "'";
    if (!node.IsMap()) {
      error(at(node), what + " must be a map with 'initial', 'final' and '" + children_key(s.level) + "', got " +
                          kind_name(node));
      return;
    }
    const std::string ck = children_key(s.level);
    check_keys(node, {"help", "initial", "final", "failure", ck, "transitions", "resets"}, "key of " + what);
    if (auto h = node["help"]) {
      if (auto v = text_of(h, "'help'")) s.help = *v;
    }
    const YAML::Node children = node[ck];
    if (!children || children.IsNull() || (children.IsMap() && children.size() == 0)) {
      error(at(node), what + " has no " + ck);
    } else if (!children.IsMap()) {
      error(at(children), "'" + ck + "' of " + what + " must be a map of name: definition, got " + kind_name(children));
    } else {
      for (auto it = children.begin(); it != children.end(); ++it) {
        State c;
        c.name = scalar_text(it->first);
        c.level = child_level(s.level);
        c.location = at(it->first);
        if (!is_name(c.name)) {
          error(c.location, std::string(to_string(c.level)) + " name '" + c.name +
                                "' must be letters, digits, '_' and '-' (no '/')");
          continue;
        }
        if (s.child_index(c.name) >= 0) continue;  // a duplicate, already reported
        const YAML::Node def = it->second;
        if (c.composite())
          parse_composite(def, c);
        else
          parse_surgeme(def, c);
        s.children.push_back(std::move(c));
      }
    }
    if (auto i = node["initial"]) {
      if (auto v = name_of(i, "'initial' of " + what)) {
        s.initial = *v;
        s.initial_location = at(i);
      }
    } else {
      error(s.location, what + " needs 'initial' (the " + to_string(child_level(s.level)) + " it starts in)");
    }
    if (auto f = node["final"]) s.final_states = names_of(f, "'final' of " + what, &s.final_locations);
    if (auto f = node["failure"]) s.failure_states = names_of(f, "'failure' of " + what, &s.failure_locations);
    if (auto t = node["transitions"]) parse_transitions(t, s, what);
    if (auto r = node["resets"]) parse_resets(r, s, what);
  }

  void parse_transitions(const YAML::Node& node, State& s, const std::string& what) {
    if (node.IsNull()) return;
    if (!node.IsSequence()) {
      error(at(node), "'transitions' of " + what + " must be a list of {from: STATE, on: TRIGGER, to: STATE}");
      return;
    }
    for (const auto& item : node) {
      const YAML::Node t = item;
      if (!t.IsMap()) {
        error(at(t), "a transition must be {from: STATE, on: TRIGGER, to: STATE}, got " + std::string(kind_name(t)));
        continue;
      }
      check_keys(t, {"from", "on", "to"}, "key of a transition");
      Transition tr;
      tr.location = at(t);
      bool ok = true;
      for (const char* key : {"from", "on", "to"}) {
        const YAML::Node v = t[key];
        if (!v) {
          error(tr.location, std::string("a transition needs '") + key + "'");
          ok = false;
          continue;
        }
        auto n = name_of(v, std::string("'") + key + "' of a transition");
        if (!n) {
          ok = false;
          continue;
        }
        if (std::string(key) == "from") {
          tr.from = *n;
          tr.from_location = at(v);
        } else if (std::string(key) == "on") {
          tr.trigger = *n;
          tr.trigger_location = at(v);
        } else {
          tr.to = *n;
          tr.to_location = at(v);
        }
      }
      if (ok) s.transitions.push_back(std::move(tr));
    }
  }

  void parse_resets(const YAML::Node& node, State& s, const std::string& what) {
    if (node.IsNull()) return;
    if (!node.IsSequence()) {
      error(at(node), "'resets' of " + what + " must be a list of {on: TRIGGER, from: [STATES], to: STATE}");
      return;
    }
    for (const auto& item : node) {
      const YAML::Node r = item;
      if (!r.IsMap()) {
        error(at(r), "a reset must be {on: TRIGGER, from: [STATES], to: STATE}, got " + std::string(kind_name(r)));
        continue;
      }
      check_keys(r, {"on", "from", "to"}, "key of a reset");
      Reset rs;
      rs.location = at(r);
      bool ok = true;
      if (auto on = r["on"]) {
        if (auto n = name_of(on, "'on' of a reset")) {
          rs.trigger = *n;
          rs.trigger_location = at(on);
        } else {
          ok = false;
        }
      } else {
        error(rs.location, "a reset needs 'on' (its trigger)");
        ok = false;
      }
      if (auto to = r["to"]) {
        if (auto n = name_of(to, "'to' of a reset")) {
          rs.to = *n;
          rs.to_location = at(to);
        } else {
          ok = false;
        }
      } else {
        error(rs.location, "a reset needs 'to' (the state it returns to)");
        ok = false;
      }
      if (auto from = r["from"]) rs.from = names_of(from, "'from' of a reset", &rs.from_locations);
      if (ok) s.resets.push_back(std::move(rs));
    }
  }

  void parse_surgeme(const YAML::Node& node, State& s) {
    const std::string what = "state '" + s.name + "'";
    if (!node.IsMap()) {
      error(at(node), what + " must be a map {surgeme: TYPE, ...}, got " + std::string(kind_name(node)));
      return;
    }
    const YAML::Node type = node["surgeme"];
    if (!type) {
      error(s.location, what + " needs 'surgeme' (one of: " + join(surgeme_types()) + ")");
      check_keys(node, all_surgeme_keys(), "key of " + what);
      return;
    }
    auto t = name_of(type, "'surgeme' of " + what);
    if (!t) return;
    const auto& keys = surgeme_keys();
    const auto k = keys.find(*t);
    if (k == keys.end()) {
      error(at(type), "unknown surgeme '" + *t + "'" + did_you_mean(*t, surgeme_types()) +
                          "; expected one of: " + join(surgeme_types()));
      return;
    }
    Surgeme& g = s.surgeme;
    g.type = *t;
    const std::vector<std::string> all = all_surgeme_keys();
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = scalar_text(it->first);
      if (std::find(k->second.begin(), k->second.end(), key) != k->second.end()) continue;
      if (std::find(all.begin(), all.end(), key) != all.end())
        error(at(it->first), "'" + key + "' does not apply to surgeme '" + g.type + "'; it takes: " + join(k->second));
      else
        error(at(it->first), "unknown key of " + what + " '" + key + "'" + did_you_mean(key, k->second) +
                                 "; surgeme '" + g.type + "' takes: " + join(k->second));
    }
    if (auto h = node["help"]) {
      if (auto v = text_of(h, "'help'")) s.help = *v;
    }
    if (auto d = node["duration_s"]) {
      if (auto v = number(d, "'duration_s' of " + what)) {
        if (*v <= 0)
          error(at(d), "'duration_s' of " + what + " must be > 0 s, got " + scalar_text(d));
        else
          g.duration_s = *v;
      }
    }
    const bool moves = g.type == "move_to" || g.type == "follow";
    if (moves) {
      if (auto tg = node["target"]) {
        if (auto v = name_of(tg, "'target' of " + what)) {
          g.target = *v;
          target_refs_.push_back({g.target, at(tg)});
        }
      } else {
        error(s.location, what + ": surgeme '" + g.type + "' needs 'target'");
      }
      if (auto o = node["offset_mm"]) {
        if (auto v = vector_mm(o, "'offset_mm' of " + what)) g.offset = *v;
      }
      if (auto sp = node["speed_mm_s"]) {
        if (auto v = number(sp, "'speed_mm_s' of " + what)) {
          if (*v <= 0)
            error(at(sp), "'speed_mm_s' of " + what + " must be > 0 mm/s, got " + scalar_text(sp));
          else
            g.speed = *v * 1e-3;
        }
      }
      if (auto c = node["contact"]) g.contact = names_of(c, "'contact' of " + what, nullptr);
    }
    if (auto tr = node["track"]) {
      if (auto v = boolean(tr, "'track' of " + what)) g.track = *v;
    }
    if (auto via = node["via"]) {
      if (!via.IsSequence()) {
        error(at(via), "'via' of " + what + " must be a list of {target: NAME, offset_mm: [x, y, z]}");
      } else {
        for (const auto& item : via) {
          const YAML::Node w = item;
          if (!w.IsMap()) {
            error(at(w),
                  "a 'via' point must be {target: NAME, offset_mm: [x, y, z]}, got " + std::string(kind_name(w)));
            continue;
          }
          check_keys(w, {"target", "offset_mm"}, "key of a 'via' point");
          Waypoint wp;
          wp.location = at(w);
          if (auto tg = w["target"]) {
            if (auto v = name_of(tg, "'target' of a 'via' point")) {
              wp.target = *v;
              target_refs_.push_back({wp.target, at(tg)});
            }
          } else {
            error(wp.location, "a 'via' point needs 'target'");
          }
          if (auto o = w["offset_mm"]) {
            if (auto v = vector_mm(o, "'offset_mm' of a 'via' point")) wp.offset = *v;
          }
          g.via.push_back(std::move(wp));
        }
      }
    }
  }

  // --- semantic checks ------------------------------------------------------

  // Whether triggers a and b can both match one event.
  bool overlap(const std::string& a, const std::string& b) const {
    if (a == b) return true;
    const TriggerDef* ta = proc_.trigger(a);
    const TriggerDef* tb = proc_.trigger(b);
    if (!ta || !tb) return false;
    return ta->event == tb->event && (ta->subject.empty() || tb->subject.empty() || ta->subject == tb->subject);
  }

  std::vector<std::string> child_names(const State& m) const {
    std::vector<std::string> names;
    for (const auto& c : m.children) names.push_back(c.name);
    return names;
  }

  // `role` names what refers to the child, e.g. "'to'"; `quote` adds the child's name after it.
  bool check_child(const State& m, const std::string& name, SourceLocation loc, const std::string& role,
                   bool quote = true) {
    if (m.child_index(name) >= 0) return true;
    error(loc, role + (quote ? " '" + name + "'" : std::string()) + " is not a " + to_string(child_level(m.level)) +
                   " of " + to_string(m.level) + " '" + m.name + "'" + did_you_mean(name, child_names(m)) +
                   "; it has: " + join(child_names(m)));
    return false;
  }

  bool check_trigger_name(const std::string& name, SourceLocation loc) {
    if (name == kDoneTrigger || proc_.trigger(name)) {
      used_triggers_.insert(name);
      return true;
    }
    const auto names = trigger_names();
    error(loc, "undeclared trigger '" + name + "'" + did_you_mean(name, names) +
                   (names.empty() ? "; declare it under 'triggers'" : "; declared: " + join(names)));
    return false;
  }

  // Checks a relative path ("a" or "a/b") against the tree; reports the first
  // part that does not exist.
  bool check_path(const State& m, const std::string& path, SourceLocation loc, const std::string& role) {
    const State* s = &m;
    std::size_t pos = 0;
    while (true) {
      const std::size_t slash = path.find('/', pos);
      const std::string part = path.substr(pos, slash == std::string::npos ? std::string::npos : slash - pos);
      if (!s->composite()) {
        error(loc, role + " '" + path + "': '" + s->name + "' is a surgeme state and has no states inside");
        return false;
      }
      const bool nested = path.find('/') != std::string::npos;
      if (!check_child(*s, part, loc, nested ? role + " '" + path + "': '" + part + "'" : role, !nested)) return false;
      s = &s->children[static_cast<std::size_t>(s->child_index(part))];
      if (slash == std::string::npos) return true;
      pos = slash + 1;
    }
  }

  void check_machine(const State& m, const StatePath& path) {
    const std::string what = std::string(to_string(m.level)) + " '" + m.name + "'";
    if (!m.initial.empty()) check_child(m, m.initial, m.initial_location, "initial");
    for (std::size_t i = 0; i < m.final_states.size(); ++i)
      check_child(m, m.final_states[i], m.final_locations[i], "final state");
    for (std::size_t i = 0; i < m.failure_states.size(); ++i) {
      const std::string& f = m.failure_states[i];
      if (check_child(m, f, m.failure_locations[i], "failure state") && m.is_final(f))
        error(m.failure_locations[i], "'" + f + "' is listed as both final and failure");
    }
    if (m.final_states.empty() && m.failure_states.empty())
      error(m.location, what + " has no 'final' state, so it can never complete");

    std::map<std::string, int> outgoing;
    for (std::size_t i = 0; i < m.transitions.size(); ++i) {
      const Transition& t = m.transitions[i];
      const bool from_ok = check_child(m, t.from, t.from_location, "'from'");
      const bool to_ok = check_child(m, t.to, t.to_location, "'to'");
      const bool on_ok = check_trigger_name(t.trigger, t.trigger_location);
      if (!from_ok) continue;
      ++outgoing[t.from];
      const State& from = m.children[static_cast<std::size_t>(m.child_index(t.from))];
      if (m.is_final(t.from) || m.is_failure(t.from))
        error(t.location, "transition from '" + t.from + "', a " + (m.is_final(t.from) ? "final" : "failure") +
                              " state: a terminal state ends its machine, nothing leaves it but resets");
      if (t.completion() && !from.composite())
        error(t.trigger_location, "'on: done' waits for a machine to complete, but '" + t.from +
                                      "' is a surgeme state; use the trigger that ends it (e.g. tool_at_target)");
      if (from.composite() && from.final_states.empty())
        error(t.location, "transition from '" + t.from + "' can never fire: " + to_string(from.level) + " '" +
                              from.name + "' has no final state");
      if (!on_ok || !to_ok) continue;
      for (std::size_t j = 0; j < i; ++j) {
        const Transition& o = m.transitions[j];
        if (o.from != t.from || !overlap(o.trigger, t.trigger)) continue;
        error(t.location, "two transitions leave '" + t.from + "' on the same event: '" + o.trigger + "' (line " +
                              std::to_string(o.location.line) + ") and '" + t.trigger + "'");
      }
    }
    for (const Reset& r : m.resets) {
      const bool on_ok = r.trigger != kDoneTrigger && check_trigger_name(r.trigger, r.trigger_location);
      if (r.trigger == kDoneTrigger) error(r.trigger_location, "'done' is for transitions; a reset needs a trigger");
      const bool to_ok = check_path(m, r.to, r.to_location, "reset target");
      if (on_ok && to_ok) check_condition_reset(m, r);
      for (std::size_t i = 0; i < r.from.size(); ++i) {
        if (!check_path(m, r.from[i], r.from_locations[i], "reset source")) continue;
        const std::string top = r.from[i].substr(0, r.from[i].find('/'));
        if (m.is_failure(top))
          error(r.from_locations[i], "reset from '" + r.from[i] + "': the procedure has ended in that failure state");
        if (!on_ok) continue;
        for (const Transition& t : m.transitions)
          if (t.from == r.from[i] && overlap(t.trigger, r.trigger))
            error(r.trigger_location, "reset on '" + r.trigger + "' from '" + r.from[i] + "' and the transition on '" +
                                          t.trigger + "' (line " + std::to_string(t.location.line) +
                                          ") leave it on the same event");
      }
    }
    // A composite child that holds a failure state ends the procedure from inside.
    std::function<bool(const State&)> holds_failure = [&](const State& x) {
      if (!x.failure_states.empty()) return true;
      for (const State& c : x.children)
        if (c.composite() && holds_failure(c)) return true;
      return false;
    };
    for (const State& c : m.children) {
      if (!m.is_final(c.name) && !m.is_failure(c.name) && outgoing[c.name] == 0 && !(c.composite() && holds_failure(c)))
        error(c.location, std::string(to_string(c.level)) + " '" + c.name +
                              "' has no way out: no transition leaves it and it is not final");
    }
    for (std::size_t i = 0; i < m.children.size(); ++i) {
      const State& c = m.children[i];
      StatePath p = path;
      p.push_back(static_cast<int>(i));
      if (c.composite()) {
        check_machine(c, p);
      } else {
        check_surgeme(c);
      }
    }
  }

  static std::vector<std::string> split(const std::string& path) {
    std::vector<std::string> parts;
    std::size_t pos = 0;
    while (true) {
      const std::size_t slash = path.find('/', pos);
      parts.push_back(path.substr(pos, slash == std::string::npos ? std::string::npos : slash - pos));
      if (slash == std::string::npos) return parts;
      pos = slash + 1;
    }
  }

  // A reset on a condition must not return into a state it leaves: while the
  // condition holds it would fire again on entry, for ever.
  void check_condition_reset(const State& m, const Reset& r) {
    const TriggerDef* t = proc_.trigger(r.trigger);
    const EventInfo* e = t ? find_event(t->event) : nullptr;
    if (!e || e->hold != EventHold::kCondition) return;
    std::vector<std::string> chain = split(r.to);
    const State* s = &m;
    for (const auto& part : chain) s = &s->children[static_cast<std::size_t>(s->child_index(part))];
    while (s->composite()) {
      const int i = s->child_index(s->initial);
      if (i < 0) break;
      s = &s->children[static_cast<std::size_t>(i)];
      chain.push_back(s->name);
    }
    bool loops = r.from.empty();
    for (const auto& f : r.from) {
      const std::vector<std::string> from = split(f);
      loops |= from.size() <= chain.size() && std::equal(from.begin(), from.end(), chain.begin());
    }
    if (loops)
      error(r.to_location, "reset on '" + r.trigger + "' (the condition '" + t->event + "') returns into '" + r.to +
                               "', a state it leaves: it would fire again at once while the condition holds");
  }

  void check_surgeme(const State& s) {
    const Surgeme& g = s.surgeme;
    if (g.type == "follow" && !g.target.empty()) {
      if (const TargetDef* t = proc_.target(g.target); t && t->source == TargetDef::Source::kFixed)
        warning(s.location, "state '" + s.name + "' follows the fixed target '" + g.target +
                                "', which never moves: move_to does the same");
    }
  }

  void check_reachable() {
    std::set<const State*> reached;
    // Marks the states along `rel` below `machine` and the initial chain below the last.
    auto enter = [&](const State& machine, const std::string& rel) {
      bool added = false;
      const State* s = &machine;
      std::size_t pos = 0;
      while (!rel.empty()) {
        const std::size_t slash = rel.find('/', pos);
        const int i = s->child_index(rel.substr(pos, slash == std::string::npos ? std::string::npos : slash - pos));
        if (i < 0) return added;
        s = &s->children[static_cast<std::size_t>(i)];
        added |= reached.insert(s).second;
        if (slash == std::string::npos) break;
        pos = slash + 1;
      }
      while (s->composite()) {
        const int i = s->child_index(s->initial);
        if (i < 0) break;
        s = &s->children[static_cast<std::size_t>(i)];
        added |= reached.insert(s).second;
      }
      return added;
    };
    auto is_reached = [&](const State& machine, const std::string& rel) {
      const State* s = &machine;
      std::size_t pos = 0;
      while (true) {
        const std::size_t slash = rel.find('/', pos);
        const int i = s->child_index(rel.substr(pos, slash == std::string::npos ? std::string::npos : slash - pos));
        if (i < 0) return false;
        s = &s->children[static_cast<std::size_t>(i)];
        if (!reached.count(s)) return false;
        if (slash == std::string::npos) return true;
        pos = slash + 1;
      }
    };
    reached.insert(&proc_.root);
    enter(proc_.root, "");
    std::function<bool(const State&)> sweep = [&](const State& m) {
      bool added = false;
      if (!reached.count(&m)) return false;
      for (const Transition& t : m.transitions)
        if (is_reached(m, t.from)) added |= enter(m, t.to);
      for (const Reset& r : m.resets) {
        bool from_reached = r.from.empty();
        for (const auto& f : r.from) from_reached |= is_reached(m, f);
        if (from_reached) added |= enter(m, r.to);
      }
      for (const State& c : m.children)
        if (c.composite()) added |= sweep(c);
      return added;
    };
    while (sweep(proc_.root)) {
    }
    std::function<void(const State&)> report = [&](const State& m) {
      // Without a valid initial state nothing inside is entered; that error is reported already.
      if (m.child_index(m.initial) < 0) return;
      for (const State& c : m.children) {
        if (!reached.count(&c)) {
          error(c.location, std::string(to_string(c.level)) + " '" + c.name + "' is unreachable: no transition or " +
                                "reset leads to it from the initial state");
        } else if (c.composite()) {
          report(c);
        }
      }
    };
    report(proc_.root);
  }

  void check_usage() {
    for (const TriggerDef& t : proc_.triggers) {
      if (!used_triggers_.count(t.name))
        warning(t.location, "trigger '" + t.name + "' is declared but no transition or reset uses it");
      const EventInfo* e = find_event(t.event);
      if (!e || t.subject.empty()) continue;
      const SourceLocation loc = trigger_subject_locations_[t.name];
      if (e->subject.empty()) {
        error(loc, "event '" + t.event + "' has no subject; remove 'subject' from trigger '" + t.name + "'");
      } else if (e->subject == "target" || e->subject == "object") {
        const TargetDef* target = proc_.target(t.subject);
        if (!target) {
          const auto names = target_names();
          error(loc, "trigger '" + t.name + "': subject '" + t.subject + "' is not a declared target" +
                         did_you_mean(t.subject, names) + (names.empty() ? "" : "; declared: " + join(names)));
        } else if (e->subject == "object" && target->source != TargetDef::Source::kObject) {
          error(loc, "trigger '" + t.name + "': event '" + t.event + "' is about a tracked object, but target '" +
                         t.subject + "' is not 'from: object'");
        }
      }
    }
    std::set<std::string> used_targets;
    for (const auto& [name, loc] : target_refs_) {
      used_targets.insert(name);
      if (proc_.target(name)) continue;
      const auto names = target_names();
      error(loc, "undeclared target '" + name + "'" + did_you_mean(name, names) +
                     (names.empty() ? "; declare it under 'targets'" : "; declared: " + join(names)));
    }
    for (const TriggerDef& t : proc_.triggers) used_targets.insert(t.subject);
    for (const TargetDef& t : proc_.targets)
      if (!used_targets.count(t.name))
        warning(t.location, "target '" + t.name + "' is declared but no surgeme or trigger uses it");
  }

  std::string file_;
  Diagnostics& diags_;
  const ProcedureCheckOptions& options_;
  std::vector<std::string> known_events_;
  Procedure proc_;
  std::map<std::string, SourceLocation> trigger_subject_locations_;
  std::vector<std::pair<std::string, SourceLocation>> target_refs_;
  std::set<std::string> used_triggers_;
};

}  // namespace

std::optional<Procedure> parse_procedure(const std::string& text, const std::string& file, Diagnostics& diags,
                                         const ProcedureCheckOptions& options) {
  return Parser(file, diags, options).parse(text);
}

std::optional<Procedure> load_procedure(const fs::path& file, Diagnostics& diags,
                                        const ProcedureCheckOptions& options) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    diags.error(file.string(), {}, "cannot read the procedure file");
    return std::nullopt;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_procedure(ss.str(), file.string(), diags, options);
}

}  // namespace mspipe::tasks
