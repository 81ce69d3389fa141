#include "mspipe/slam/feature_filter.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include "mspipe/error.hpp"
#include "mspipe/io/text_lines.hpp"
#include "mspipe/runtime/diagnostics.hpp"

namespace mspipe {

// --- input and verdict ----------------------------------------------------------

void FeatureFilterInput::resize_to_keypoints() {
  const std::size_t n = keypoints.size();
  has_previous.resize(n, false);
  previous_pixel.resize(n, Eigen::Vector2d::Zero());
  has_map_point.resize(n, false);
  map_point_world.resize(n, Eigen::Vector3d::Zero());
  map_point_id.resize(n, 0);
}

std::string FeatureFilterInput::check() const {
  const std::size_t n = keypoints.size();
  auto wrong = [n](const char* what, std::size_t size) {
    return std::string(what) + " has " + std::to_string(size) + " entries for " + std::to_string(n) + " keypoints";
  };
  if (has_previous.size() != n) return wrong("has_previous", has_previous.size());
  if (previous_pixel.size() != n) return wrong("previous_pixel", previous_pixel.size());
  if (has_map_point.size() != n) return wrong("has_map_point", has_map_point.size());
  if (map_point_world.size() != n) return wrong("map_point_world", map_point_world.size());
  if (map_point_id.size() != n) return wrong("map_point_id", map_point_id.size());
  if (!suspected_dynamic.empty() && suspected_dynamic.size() != n)
    return wrong("suspected_dynamic", suspected_dynamic.size());
  if (!camera.valid()) return "the camera model is not valid (size and focal lengths must be positive)";
  return {};
}

void FeatureFilterVerdict::reset(std::size_t n) {
  dynamic.assign(n, 0);
  tested.assign(n, 0);
  object.clear();
  num_objects = 0;
}

FeatureFilter::~FeatureFilter() = default;

void FeatureFilter::evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) {
  verdict.reset(input.keypoints.size());
  classify(input, verdict.dynamic);
  verdict.tested.assign(input.keypoints.size(), 1);
}

// --- registry -------------------------------------------------------------------

namespace {

struct Entry {
  std::uint64_t id = 0;
  FeatureFilterInfo info;
};

struct FilterRegistry {
  std::mutex mutex;
  // Every registration of a name, first one first: more than one is a conflict.
  std::map<std::string, std::vector<std::unique_ptr<Entry>>> by_name;
  std::map<std::uint64_t, std::string> invalid;  // registration id -> problem
  std::uint64_t next_id = 1;
};

// Never destroyed: plugins unregister from their own static destructors, which
// may run after the core's at process exit.
FilterRegistry& registry() {
  static FilterRegistry* r = new FilterRegistry;
  return *r;
}

std::string origin_of(const void* address) {
  Dl_info info{};
  if (address != nullptr && dladdr(address, &info) != 0 && info.dli_fname != nullptr && info.dli_fname[0] != '\0')
    return info.dli_fname;
  return "an unknown library";
}

std::string declaration_problem(const FeatureFilterInfo& info) {
  const std::string who = "feature filter '" + info.name + "' (registered by " + info.origin + ")";
  if (info.name.empty()) return "a feature filter with an empty name (registered by " + info.origin + ")";
  for (char c : info.name)
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_'))
      return who + ": the name may hold only a-z, 0-9 and '_'";
  if (!info.make) return who + ": no factory (`make` is empty and the class has no constructor from Params)";
  std::set<std::string> seen;
  for (const ParamSpec& p : info.params) {
    if (p.name().empty() || p.name().find_first_of(".=") != std::string::npos)
      return who + ": parameter name '" + p.name() + "' must be non-empty without '.' or '='";
    if (!seen.insert(p.name()).second) return who + ": parameter '" + p.name() + "' is declared twice";
  }
  return {};
}

std::string conflict_message(const std::string& name, const std::vector<std::unique_ptr<Entry>>& entries) {
  std::string m = "feature filter '" + name + "' is registered twice: by " + entries[0]->info.origin;
  for (std::size_t i = 1; i < entries.size(); ++i) m += " and by " + entries[i]->info.origin;
  return m + "; remove one of the libraries from the plugin path or rename one filter";
}

// Adds an entry; returns its id, or throws PluginError (nothing added).
std::uint64_t add_entry(FeatureFilterInfo info, bool allow_conflict) {
  if (std::string problem = declaration_problem(info); !problem.empty()) throw PluginError(problem);
  FilterRegistry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  auto& entries = r.by_name[info.name];
  if (!entries.empty() && !allow_conflict) {
    const std::string name = info.name;
    entries.push_back(std::make_unique<Entry>(Entry{0, std::move(info)}));
    const std::string message = conflict_message(name, entries);
    entries.pop_back();
    throw PluginError(message);
  }
  const std::uint64_t id = r.next_id++;
  entries.push_back(std::make_unique<Entry>(Entry{id, std::move(info)}));
  return id;
}

}  // namespace

__attribute__((noinline)) void register_feature_filter(FeatureFilterInfo info) {
  if (info.origin.empty()) info.origin = origin_of(__builtin_extract_return_addr(__builtin_return_address(0)));
  add_entry(std::move(info), false);
}

FeatureFilterRegistration::FeatureFilterRegistration(FeatureFilterInfo info) noexcept {
  try {
    if (info.origin.empty()) info.origin = origin_of(this);
    const std::string problem = declaration_problem(info);
    if (!problem.empty()) {
      FilterRegistry& r = registry();
      std::lock_guard<std::mutex> lock(r.mutex);
      id_ = r.next_id++;
      r.invalid[id_] = problem;
      return;
    }
    // A conflict is kept (both entries) and reported on lookup: this runs
    // while a library loads, where an exception would abort the process.
    id_ = add_entry(std::move(info), true);
  } catch (...) {
    id_ = 0;  // out of memory while loading a library: nothing sensible to record
  }
}

FeatureFilterRegistration::~FeatureFilterRegistration() {
  if (id_ == 0) return;
  FilterRegistry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.invalid.erase(id_);
  for (auto it = r.by_name.begin(); it != r.by_name.end(); ++it) {
    auto& entries = it->second;
    auto e = std::find_if(entries.begin(), entries.end(), [&](const auto& x) { return x->id == id_; });
    if (e == entries.end()) continue;
    entries.erase(e);
    if (entries.empty()) r.by_name.erase(it);
    return;
  }
}

const FeatureFilterInfo* find_feature_filter(const std::string& name) {
  FilterRegistry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  auto it = r.by_name.find(name);
  if (it == r.by_name.end() || it->second.empty()) return nullptr;
  if (it->second.size() > 1) throw PluginError(conflict_message(name, it->second));
  return &it->second.front()->info;
}

std::vector<std::string> feature_filter_names() {
  FilterRegistry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [name, entries] : r.by_name)
    if (!entries.empty()) names.push_back(name);
  return names;  // std::map: already sorted
}

std::vector<std::string> feature_filter_problems() {
  FilterRegistry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> problems;
  for (const auto& [name, entries] : r.by_name)
    if (entries.size() > 1) problems.push_back(conflict_message(name, entries));
  for (const auto& [id, problem] : r.invalid) problems.push_back(problem);
  return problems;
}

// --- selection and parameters ---------------------------------------------------

namespace {

std::string unquote(const std::string& s) {
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front())
    return s.substr(1, s.size() - 2);
  return s;
}

std::string join(const std::vector<std::string>& items, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

std::string registered_list() {
  const std::vector<std::string> names = feature_filter_names();
  return names.empty() ? std::string("no feature filter is registered") : "registered: " + join(names, ", ");
}

std::string unknown_filter(const std::string& name) {
  return "unknown feature filter '" + name + "'" + did_you_mean(name, feature_filter_names()) + "; " +
         registered_list();
}

// One scalar of `type` from text (the pipeline's reading); nullopt with `error` set when it does not parse.
std::optional<ParamValue> parse_scalar(ParamType type, const std::string& text, std::string& error) {
  const bool is_text = type == ParamType::kString || type == ParamType::kPath || type == ParamType::kArtifact;
  std::string wanted;
  if (auto v = parse_param_scalar(type, is_text ? unquote(text) : text, &wanted)) return v;
  error = "must be " + wanted + ", got '" + text + "'";
  return std::nullopt;
}

std::optional<ParamValue> parse_value(ParamType type, const std::string& raw, std::string& error) {
  const bool is_list = type == ParamType::kIntList || type == ParamType::kRealList || type == ParamType::kStringList;
  if (!is_list) return parse_scalar(type, raw, error);
  std::string inner = raw;
  if (!inner.empty() && inner.front() == '[') {
    if (inner.back() != ']') {
      error = "list '" + raw + "' has no closing ']'";
      return std::nullopt;
    }
    inner = trimmed(inner.substr(1, inner.size() - 2));
  }
  const ParamType element = type == ParamType::kIntList    ? ParamType::kInt
                            : type == ParamType::kRealList ? ParamType::kReal
                                                           : ParamType::kString;
  std::vector<std::int64_t> ints;
  std::vector<double> reals;
  std::vector<std::string> texts;
  if (!inner.empty()) {
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = inner.find(',', start);
      const std::string item =
          trimmed(inner.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      auto v = parse_scalar(element, item, error);
      if (!v) {
        error = "list element " + error;
        return std::nullopt;
      }
      if (auto i = std::get_if<std::int64_t>(&*v)) ints.push_back(*i);
      if (auto d = std::get_if<double>(&*v)) reals.push_back(*d);
      if (auto s = std::get_if<std::string>(&*v)) texts.push_back(*s);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  if (type == ParamType::kIntList) return ParamValue{ints};
  if (type == ParamType::kRealList) return ParamValue{reals};
  return ParamValue{texts};
}

std::vector<std::string> param_names(const FeatureFilterInfo& info) {
  std::vector<std::string> names;
  for (const ParamSpec& p : info.params) names.push_back(p.name());
  return names;
}

}  // namespace

std::vector<std::string> parse_feature_filter_names(const std::vector<std::string>& filters) {
  std::vector<std::string> names, problems;
  bool none = false;
  for (const std::string& element : filters) {
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = element.find(',', start);
      const std::string name =
          trimmed(element.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (name == "none") {
        none = true;
      } else if (!name.empty()) {
        if (std::find(names.begin(), names.end(), name) != names.end()) {
          problems.push_back("feature filter '" + name + "' is selected twice");
        } else {
          try {
            if (find_feature_filter(name) == nullptr) problems.push_back(unknown_filter(name));
          } catch (const PluginError& e) {
            problems.push_back(e.what());
          }
          names.push_back(name);
        }
      }
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  if (none && !names.empty()) problems.push_back("filters: 'none' cannot be combined with other filters");
  if (!problems.empty()) throw ConfigError("filters: " + join(problems, "; "));
  return names;
}

std::vector<FeatureFilterSelection> parse_feature_filter_params(const std::vector<std::string>& filters,
                                                                const std::vector<std::string>& filter_params) {
  std::vector<FeatureFilterSelection> selected;
  for (const std::string& name : parse_feature_filter_names(filters))
    selected.push_back({name, Params(find_feature_filter(name)->params)});

  std::vector<std::string> problems;
  std::set<std::string> assigned;  // "name.param" already set by a text
  for (const std::string& raw : filter_params) {
    const std::string text = trimmed(raw);
    auto problem = [&](const std::string& what) { problems.push_back("filter_params '" + text + "': " + what); };
    const std::size_t eq = text.find('=');
    const std::string key = trimmed(text.substr(0, eq));
    const std::size_t dot = key.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot == 0 || dot + 1 == key.size()) {
      problem("expected FILTER.PARAM=VALUE, e.g. epipolar.threshold_px=1.5");
      continue;
    }
    const std::string filter = key.substr(0, dot), param = key.substr(dot + 1);
    const std::string value_text = trimmed(text.substr(eq + 1));
    const FeatureFilterInfo* info = nullptr;
    try {
      info = find_feature_filter(filter);
    } catch (const PluginError& e) {
      problem(e.what());
      continue;
    }
    if (info == nullptr) {
      problem(unknown_filter(filter));
      continue;
    }
    auto spec =
        std::find_if(info->params.begin(), info->params.end(), [&](const ParamSpec& p) { return p.name() == param; });
    if (spec == info->params.end()) {
      const std::vector<std::string> names = param_names(*info);
      problem("feature filter '" + filter + "' has no parameter '" + param + "'" + did_you_mean(param, names) +
              (names.empty() ? std::string("; it takes none") : "; its parameters: " + join(names, ", ")));
      continue;
    }
    if (!assigned.insert(key).second) {
      problem("'" + key + "' is set twice");
      continue;
    }
    std::string error;
    std::optional<ParamValue> value = parse_value(spec->type(), value_text, error);
    if (!value) {
      problem("parameter '" + param + "' " + error);
      continue;
    }
    if (auto bad = spec->check(*value)) {
      problem(*bad);
      continue;
    }
    // A filter that is not selected: checked above, then dropped.
    auto target = std::find_if(selected.begin(), selected.end(), [&](const auto& s) { return s.name == filter; });
    if (target != selected.end()) target->params.set(param, std::move(*value));
  }
  // The final word on each selected filter (also catches required parameters left unset).
  for (const FeatureFilterSelection& s : selected)
    for (const std::string& p : validate_params(find_feature_filter(s.name)->params, s.params))
      problems.push_back("feature filter '" + s.name + "': " + p + " (set it in filter_params as " + s.name +
                         ".PARAM=VALUE)");
  if (!problems.empty()) throw ConfigError(join(problems, "; "));
  return selected;
}

std::unique_ptr<FeatureFilter> make_feature_filter(const std::string& name, const Params& params) {
  const FeatureFilterInfo* info = find_feature_filter(name);
  if (info == nullptr) throw ConfigError(unknown_filter(name));
  const std::vector<std::string> problems = validate_params(info->params, params);
  if (!problems.empty()) throw ConfigError("feature filter '" + name + "': " + join(problems, "; "));
  std::unique_ptr<FeatureFilter> filter = info->make(params);
  if (!filter) throw Error("feature filter '" + name + "' (from " + info->origin + ") made no filter");
  return filter;
}

}  // namespace mspipe
