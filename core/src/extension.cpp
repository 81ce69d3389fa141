#include "mspipe/extension.hpp"

#include <algorithm>
#include <cctype>
#include <optional>
#include <set>

#include "mspipe/error.hpp"
#include "mspipe/io/text_lines.hpp"
#include "mspipe/runtime/diagnostics.hpp"

namespace mspipe {

ExtensionCatalog::~ExtensionCatalog() = default;

std::string ExtensionCatalog::extension_origin(const std::string&, const std::string&) const { return {}; }

namespace {

class EmptyCatalog final : public ExtensionCatalog {
 public:
  const ExtensionSpec* find_extension(const std::string&, const std::string&) const override { return nullptr; }
  std::vector<std::string> extension_names(const std::string&) const override { return {}; }
};

bool is_identifier(const std::string& s) {
  if (s.empty()) return false;
  for (const char c : s)
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_'))
      return false;
  return true;
}

std::string join(const std::vector<std::string>& items, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

std::string unquote(const std::string& s) {
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front())
    return s.substr(1, s.size() - 2);
  return s;
}

// Calls `f` with each trimmed item of a comma-separated text.
template <class F>
void for_each_item(const std::string& text, F&& f) {
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    f(trimmed(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) return;
    start = comma + 1;
  }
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
  ParamListBuilder list;
  bool ok = true;
  if (!inner.empty()) {
    for_each_item(inner, [&](const std::string& item) {
      if (!ok) return;
      auto v = parse_scalar(element, item, error);
      if (!v) {
        error = "list element " + error;
        ok = false;
        return;
      }
      list.add(*v);
    });
  }
  if (!ok) return std::nullopt;
  return list.value(type);
}

std::string unknown_extension(const ExtensionCatalog& catalog, const std::string& kind, const std::string& name) {
  const std::vector<std::string> names = catalog.extension_names(kind);
  return "unknown " + extension_noun(kind) + " '" + name + "'" + did_you_mean(name, names) + "; " +
         (names.empty() ? "no " + extension_noun(kind) + " is registered" : "registered: " + join(names, ", "));
}

}  // namespace

const ExtensionCatalog& empty_extension_catalog() {
  static const EmptyCatalog empty;
  return empty;
}

std::string extension_noun(const std::string& kind) {
  std::string noun = kind;
  std::replace(noun.begin(), noun.end(), '_', ' ');
  return noun;
}

std::string extension_spec_problem(const ExtensionSpec& spec) {
  if (!is_identifier(spec.kind)) return "an extension kind '" + spec.kind + "' must be non-empty and of a-z, 0-9, '_'";
  const std::string who = extension_noun(spec.kind) + " '" + spec.name + "'";
  if (!is_identifier(spec.name)) return who + ": the name must be non-empty and of a-z, 0-9 and '_'";
  std::set<std::string> seen;
  for (const ParamSpec& p : spec.params) {
    if (p.name().empty() || p.name().find_first_of(".=") != std::string::npos)
      return who + ": parameter name '" + p.name() + "' must be non-empty without '.' or '='";
    if (!seen.insert(p.name()).second) return who + ": parameter '" + p.name() + "' is declared twice";
  }
  return {};
}

std::vector<std::string> parse_extension_names(const ExtensionCatalog& catalog, const std::string& kind,
                                               const std::vector<std::string>& names,
                                               const ExtensionParamNames& param_names) {
  std::vector<std::string> selected, problems;
  bool none = false;
  for (const std::string& element : names) {
    for_each_item(element, [&](const std::string& name) {
      if (name == "none") {
        none = true;
      } else if (!name.empty()) {
        if (std::find(selected.begin(), selected.end(), name) != selected.end()) {
          problems.push_back(extension_noun(kind) + " '" + name + "' is selected twice");
          return;
        }
        if (catalog.find_extension(kind, name) == nullptr) problems.push_back(unknown_extension(catalog, kind, name));
        selected.push_back(name);
      }
    });
  }
  if (none && !selected.empty()) problems.push_back("'none' cannot be combined with others");
  if (!problems.empty()) throw ConfigError(param_names.names + ": " + join(problems, "; "));
  return selected;
}

std::vector<ExtensionSelection> parse_extension_settings(const ExtensionCatalog& catalog, const std::string& kind,
                                                         const std::vector<std::string>& names,
                                                         const std::vector<std::string>& settings,
                                                         const ExtensionParamNames& param_names) {
  const std::string noun = extension_noun(kind);
  std::vector<ExtensionSelection> selected;
  for (const std::string& name : parse_extension_names(catalog, kind, names, param_names))
    selected.push_back({name, Params(catalog.find_extension(kind, name)->params)});

  std::vector<std::string> problems;
  std::set<std::string> assigned;  // "name.param" already set by a text
  for (const std::string& raw : settings) {
    const std::string text = trimmed(raw);
    auto problem = [&](const std::string& what) {
      problems.push_back(param_names.settings + " '" + text + "': " + what);
    };
    const std::size_t eq = text.find('=');
    const std::string key = trimmed(text.substr(0, eq));
    const std::size_t dot = key.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot == 0 || dot + 1 == key.size()) {
      problem("expected NAME.PARAM=VALUE, the " + noun + " NAME's parameter PARAM");
      continue;
    }
    const std::string name = key.substr(0, dot), param = key.substr(dot + 1);
    const ExtensionSpec* spec = catalog.find_extension(kind, name);
    if (spec == nullptr) {
      problem(unknown_extension(catalog, kind, name));
      continue;
    }
    auto p =
        std::find_if(spec->params.begin(), spec->params.end(), [&](const ParamSpec& s) { return s.name() == param; });
    if (p == spec->params.end()) {
      std::vector<std::string> known;
      for (const ParamSpec& s : spec->params) known.push_back(s.name());
      problem(noun + " '" + name + "' has no parameter '" + param + "'" + did_you_mean(param, known) +
              (known.empty() ? std::string("; it takes none") : "; its parameters: " + join(known, ", ")));
      continue;
    }
    if (!assigned.insert(key).second) {
      problem("'" + key + "' is set twice");
      continue;
    }
    std::string error;
    std::optional<ParamValue> value = parse_value(p->type(), trimmed(text.substr(eq + 1)), error);
    if (!value) {
      problem("parameter '" + param + "' " + error);
      continue;
    }
    if (auto bad = p->check(*value)) {
      problem(*bad);
      continue;
    }
    // An extension that is not selected: checked above, then dropped.
    auto target = std::find_if(selected.begin(), selected.end(), [&](const auto& s) { return s.name == name; });
    if (target != selected.end()) target->params.set(param, std::move(*value));
  }
  // The final word on each selected extension (also catches required parameters left unset).
  for (const ExtensionSelection& s : selected)
    for (const std::string& p : validate_params(catalog.find_extension(kind, s.name)->params, s.params))
      problems.push_back(noun + " '" + s.name + "': " + p + " (set it in " + param_names.settings + " as " + s.name +
                         ".PARAM=VALUE)");
  if (!problems.empty()) throw ConfigError(join(problems, "; "));
  return selected;
}

}  // namespace mspipe
