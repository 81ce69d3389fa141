#include "mspipe/runtime/pipeline.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <queue>
#include <set>
#include <sstream>
#include <unordered_map>

#include "mspipe/error.hpp"
#include "mspipe/extension.hpp"
#include "mspipe/io/text_lines.hpp"
#include "mspipe/runtime/yaml_checks.hpp"
#include "mspipe/version.hpp"

namespace mspipe {

namespace fs = std::filesystem;

int Pipeline::node_index(const std::string& n) const {
  for (std::size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].name == n) return static_cast<int>(i);
  return -1;
}

namespace {

SourceLocation at(const YAML::Mark& m) { return yaml_location(m); }
SourceLocation at(const YAML::Node& n) { return yaml_location(n); }

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

const char* kind_name(const YAML::Node& n) { return yaml_kind_name(n); }

std::string scalar_text(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

class Parser {
 public:
  Parser(const fs::path& file, const PipelineOverrides& overrides, const Registry& registry, Diagnostics& diags)
      : file_(file.string()), overrides_(overrides), registry_(registry), diags_(diags) {
    std::error_code ec;
    pipeline_dir_ = fs::absolute(file, ec).parent_path();
    pipeline_.file = file;
    pipeline_.name = file.stem().string();
  }

  Pipeline parse(const std::string& text) {
    std::istringstream lines(text);
    for (std::string line; std::getline(lines, line);) source_lines_.push_back(line);
    if (!check_text(text)) return std::move(pipeline_);
    if (const SourceLocation hang = yaml_parser_hang_at(text); hang.line > 0) {
      error(hang,
            "a ',' here is not YAML (a list item separator outside a list); a pipeline file starts with "
            "'mspipe: 1'");
      return std::move(pipeline_);
    }
    if (const SourceLocation quoted = yaml_quoted_root_at(text); quoted.line > 0) {
      error(quoted, "the top level is a quoted text, not keys and values; a pipeline file starts with 'mspipe: 1'");
      return std::move(pipeline_);
    }
    YAML::Node root;
    try {
      std::vector<YAML::Node> documents = YAML::LoadAll(text);
      if (documents.size() > 1) {
        error(at(documents[1]), "a pipeline file holds one YAML document; remove the '---' before line " +
                                    std::to_string(at(documents[1]).line));
        return std::move(pipeline_);
      }
      if (!documents.empty()) root = documents[0];
    } catch (const YAML::ParserException& e) {
      error(at(e.mark), "YAML syntax: " + e.msg);
      return std::move(pipeline_);
    }
    if (!check_yaml_structure(root, file_, diags_)) return std::move(pipeline_);
    if (!root.IsMap()) {
      error(root.IsDefined() && !root.IsNull() ? at(root) : SourceLocation{1, 1},
            "a pipeline file is a map with 'mspipe', 'nodes' and 'edges'");
      return std::move(pipeline_);
    }
    check_keys(root, {"mspipe", "description", "args", "nodes", "edges"}, "top-level key");
    parse_version(root);
    if (auto d = root["description"]) {
      if (d.IsScalar())
        pipeline_.description = d.Scalar();
      else if (!d.IsNull())
        error(at(d), "'description' must be text, got " + std::string(kind_name(d)));
    }
    parse_args(root["args"]);
    parse_nodes(root);
    parse_edges(root["edges"]);
    check_graph();
    return std::move(pipeline_);
  }

 private:
  void error(SourceLocation loc, std::string message) { diags_.error(file_, loc, std::move(message)); }

  // What yaml-cpp reports badly, checked on the text first: control bytes and
  // invalid UTF-8 (a binary file: its bytes were echoed raw into messages),
  // tabs in indentation ("end of map not found") and flow nesting deeper than
  // kMaxDepth ("bad file", or a stack overflow deeper still). Every tab line
  // is reported; the first byte problem stops the scan.
  bool check_text(const std::string& text) {
    constexpr int kMaxDepth = 64;
    bool ok = true, indent = true, in_comment = false;
    char quote = 0;
    int line = 1, column = 0, depth = 0;
    for (std::size_t i = 0; i < text.size(); ++i) {
      const auto c = static_cast<unsigned char>(text[i]);
      ++column;
      if (c == '\n') {
        ++line;
        column = 0;
        indent = true;
        in_comment = false;
        if (quote == '\'') quote = 0;  // (plain scalars end at the line; a quoted one may go on: kept simple)
        continue;
      }
      if ((c < 0x20 && c != '\t' && c != '\r') || c == 0x7f) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", c);
        error({line, column}, std::string("control byte ") + hex + " in the file: a pipeline is text (a binary file?)");
        return false;
      }
      if (c >= 0x80) {
        // A UTF-8 sequence: a lead byte and its continuation bytes.
        const int extra = c >= 0xf0 && c < 0xf5 ? 3 : c >= 0xe0 ? 2 : c >= 0xc2 && c < 0xe0 ? 1 : -1;
        bool valid = extra > 0 && i + extra < text.size();
        for (int k = 1; valid && k <= extra; ++k) valid = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
        if (!valid || extra < 0) {
          error({line, column}, "the file is not UTF-8 text (a binary file?)");
          return false;
        }
        i += extra;
        indent = false;
        continue;
      }
      if (indent && c == '\t') {
        error({line, column}, "a tab in the indentation: YAML indents with spaces only");
        ok = false;
        indent = false;
        continue;
      }
      if (c != ' ' && c != '\t') indent = false;
      if (in_comment) continue;
      if (quote) {
        if (c == static_cast<unsigned char>(quote)) quote = 0;
        continue;
      }
      if (c == '#' && (column == 1 || text[i - 1] == ' ' || text[i - 1] == '\t')) in_comment = true;
      if (c == '"' || c == '\'') quote = static_cast<char>(c);
      if (c == '[' || c == '{') {
        if (++depth > kMaxDepth) {
          error({line, column}, "nested deeper than " + std::to_string(kMaxDepth) +
                                    " levels: a pipeline needs a handful (a generated or corrupted file?)");
          return false;
        }
      }
      if ((c == ']' || c == '}') && depth > 0) --depth;
    }
    return ok;
  }

  void check_keys(const YAML::Node& map, const std::vector<std::string>& allowed, const std::string& what) {
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string key = scalar_text(it->first);
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        error(at(it->first),
              "unknown " + what + " '" + key + "'" + did_you_mean(key, allowed) + "; expected one of: " + list);
      }
    }
  }

  void parse_version(const YAML::Node& root) {
    YAML::Node v = root["mspipe"];
    if (!v) {
      error({1, 1}, "missing 'mspipe: " + std::to_string(kPipelineFormatVersion) + "' (the pipeline format version)");
      return;
    }
    if (!v.IsScalar() || v.Scalar() != std::to_string(kPipelineFormatVersion))
      error(at(v), "unsupported pipeline format version '" + scalar_text(v) + "': this mspipe reads version " +
                       std::to_string(kPipelineFormatVersion));
  }

  void parse_args(const YAML::Node& args) {
    std::set<std::string> declared;
    if (args && !args.IsNull()) {
      if (!args.IsMap()) {
        error(at(args),
              "'args' must be a map of name: {default: VALUE, help: TEXT}, got " + std::string(kind_name(args)));
      } else {
        for (auto it = args.begin(); it != args.end(); ++it)
          declared_args_.emplace(scalar_text(it->first), at(it->first));
        for (auto it = args.begin(); it != args.end(); ++it) {
          PipelineArg a;
          a.name = scalar_text(it->first);
          a.location = at(it->first);
          if (!is_identifier(a.name)) {
            error(a.location, "argument name '" + a.name + "' must be letters, digits and '_'");
            continue;
          }
          if (a.name == "MSPIPE_DATA") {
            error(a.location, "argument name 'MSPIPE_DATA' is taken: ${MSPIPE_DATA} is mspipe's data folder");
            continue;
          }
          const YAML::Node def = it->second;  // a copy: the iterator yields a temporary
          bool has_default = false;
          if (def.IsMap()) {
            check_keys(def, {"default", "help"}, "key of argument '" + a.name + "'");
            if (auto d = def["default"]) {
              has_default = true;
              if (d.IsMap())
                error(at(d), "the default of argument '" + a.name + "' must be a value or a list, got a map");
              a.value = d.IsNull() ? "" : scalar_text(d);
              // Defaults may use arguments declared before them: root: /data, seq: "${root}/v1".
              if (d.IsScalar()) {
                bool from_cli = false;
                substitute(d, a.value, from_cli);
              }
            }
            if (auto h = def["help"]) a.help = scalar_text(h);
          } else if (def.IsScalar() || def.IsSequence()) {
            has_default = true;  // shorthand: name: value
            a.value = scalar_text(def);
          } else if (!def.IsNull()) {
            error(at(def), "argument '" + a.name + "' must be {default: VALUE, help: TEXT}");
          }
          if (auto o = overrides_.set.find(a.name); o != overrides_.set.end()) {
            a.value = o->second;
            a.overridden = true;
          } else if (!has_default) {
            error(a.location, "argument '" + a.name + "' has no default: give it with --set " + a.name + "=VALUE");
          }
          declared.insert(a.name);
          pipeline_.args.push_back(std::move(a));
        }
      }
    }
    std::vector<std::string> names(declared.begin(), declared.end());
    for (const auto& [name, value] : overrides_.set)
      if (!declared.count(name))
        error({}, "--set " + name + "=" + value + ": the pipeline has no argument '" + name + "'" +
                      did_you_mean(name, names));
  }

  const PipelineArg* find_arg(const std::string& name) const {
    for (const auto& a : pipeline_.args)
      if (a.name == name) return &a;
    return nullptr;
  }

  // Replaces every ${NAME}. Reports unknown names at their column. Sets
  // `from_command_line` when the text starts with an argument given by --set.
  bool substitute(const YAML::Node& scalar, std::string& text, bool& from_command_line) {
    from_command_line = false;
    const SourceLocation loc = at(scalar);
    // The column of "${" is exact for plain and quoted one-line scalars; for
    // block scalars and escaped text the error points at the scalar's start.
    char first = ' ';
    if (loc.line >= 1 && static_cast<std::size_t>(loc.line) <= source_lines_.size() &&
        static_cast<std::size_t>(loc.column) <= source_lines_[loc.line - 1].size())
      first = source_lines_[loc.line - 1][loc.column - 1];
    const bool quoted = first == '"' || first == '\'';
    const bool exact_columns = first != '|' && first != '>' && first != '!' && first != '&' &&
                               text.find('\n') == std::string::npos &&
                               !(first == '"' && text.find('\\') != std::string::npos);
    std::string out;
    bool ok = true;
    std::size_t pos = 0;
    while (true) {
      const std::size_t open = text.find("${", pos);
      if (open == std::string::npos) break;
      const std::size_t close = text.find('}', open + 2);
      const SourceLocation here =
          exact_columns ? SourceLocation{loc.line, loc.column + (quoted ? 1 : 0) + static_cast<int>(open)} : loc;
      if (close == std::string::npos) {
        error(here, "unterminated '${' in '" + text + "'");
        return false;
      }
      const std::string name = text.substr(open + 2, close - open - 2);
      out += text.substr(pos, open - pos);
      if (name == "MSPIPE_DATA") {
        const fs::path data = mspipe_data_dir();
        std::error_code ec;
        if (!fs::is_directory(data, ec)) {
          error(here, "${MSPIPE_DATA} is " + data.string() +
                          ", which is not a folder: set the environment variable MSPIPE_DATA to mspipe's data "
                          "folder (PREFIX/share/mspipe)");
          ok = false;
        }
        out += data.string();
      } else if (const PipelineArg* a = find_arg(name)) {
        if (open == 0 && a->overridden) {
          from_command_line = true;
          cli_arg_ = a->name;
        }
        out += a->value;
      } else if (const auto later = declared_args_.find(name); later != declared_args_.end()) {
        // Declared, but not before this default (further down, or this very argument).
        error(here, "argument '" + name + "' is not declared above this default (it is on line " +
                        std::to_string(later->second.line) +
                        "): a default can use only the arguments declared before it; move '" + name + "' up");
        ok = false;
      } else {
        std::vector<std::string> names;
        for (const auto& arg : pipeline_.args) names.push_back(arg.name);
        error(here, "undefined argument '${" + name + "}'" + did_you_mean(name, names) +
                        (names.empty() ? "; declare it under 'args'" : ""));
        ok = false;
      }
      pos = close + 1;
    }
    out += text.substr(pos);
    text = std::move(out);
    return ok;
  }

  // One YAML scalar converted to the element type of `spec`.
  std::optional<ParamValue> convert_scalar(const ParamSpec& spec, ParamType type, const YAML::Node& node,
                                           std::string text, bool from_command_line) {
    const SourceLocation loc = at(node);
    auto bad = [&](const char* wanted) {
      // Say which node, and when the value came from the command line, which --set gave it.
      error(loc, (node_name_.empty() ? std::string() : "node '" + node_name_ + "': ") + "parameter '" + spec.name() +
                     "' must be " + wanted + ", got '" + text + "'" +
                     (from_command_line ? " (from --set " + cli_arg_ + "=" + text + ")" : std::string()));
      return std::nullopt;
    };
    switch (type) {
      case ParamType::kBool:
      case ParamType::kInt:
      case ParamType::kReal: {
        std::string wanted;
        if (auto v = parse_param_scalar(type, text, &wanted)) return v;
        return bad(wanted.c_str());
      }
      case ParamType::kString:
      case ParamType::kArtifact:
        return ParamValue{std::move(text)};
      case ParamType::kPath: {
        if (text.empty()) return ParamValue{std::string()};
        fs::path p(text);
        if (p.is_relative()) p = (from_command_line ? overrides_.working_dir : pipeline_dir_) / p;
        return ParamValue{p.lexically_normal().string()};
      }
      default:
        return std::nullopt;
    }
  }

  // The text of a scalar after ${...} substitution; nullopt (error reported) when that fails.
  std::optional<std::string> substituted(const YAML::Node& scalar) {
    std::string text = scalar.Scalar();
    bool from_cli = false;
    if (!substitute(scalar, text, from_cli)) return std::nullopt;
    return text;
  }

  // The parameter names a stage selects and sets `kind` with (for messages):
  // its parameters that select and set extensions of that kind.
  static ExtensionParamNames extension_param_names(const StageSpec& stage, const std::string& kind) {
    ExtensionParamNames names;
    for (const ParamSpec& p : stage.params()) {
      if (p.extension_kind() != kind) continue;
      (p.extension_settings_only() ? names.settings : names.names) = p.name();
    }
    return names;
  }

  // Checks one element of a parameter that selects or sets extensions with
  // the registry's own parsers (names, or NAME.PARAM=VALUE), reporting their
  // problem at `loc`. False when there is one.
  // `map_key` ("name.param"), for a setting of the map form: named so, not as the text it became.
  bool check_extension_element(const std::string& kind, const ExtensionParamNames& param_names,
                               const std::string& element, SourceLocation loc, bool settings_only,
                               const std::string& map_key = {}) {
    try {
      if (settings_only || element.find('=') != std::string::npos)
        parse_extension_settings(registry_, kind, {}, {element}, param_names);  // checked even when not selected
      else
        parse_extension_names(registry_, kind, {element}, param_names);
      return true;
    } catch (const ConfigError& e) {
      std::string message = e.what();
      const std::string as_text = param_names.settings + " '" + element + "': ";
      if (!map_key.empty() && message.compare(0, as_text.size(), as_text) == 0)
        message = param_names.names + ": " + map_key + ": " + message.substr(as_text.size());
      error(loc, "node '" + node_name_ + "': " + message);
      return false;
    }
  }

  // A parameter that selects or sets extensions (ParamSpec::selects_extensions,
  // sets_extensions): the list form (elements, or one comma-separated text as
  // a ${filters} argument gives) or, for a selection, the map form
  // NAME: {PARAM: VALUE}. The value is the names, then NAME.PARAM=VALUE for
  // each setting; every element is checked against the registered extensions
  // here, at its own line and column.
  std::optional<ParamValue> convert_extensions(const StageSpec& stage, const ParamSpec& spec, const YAML::Node& node) {
    const std::string& kind = spec.extension_kind();
    const std::string noun = extension_noun(kind);
    const ExtensionParamNames param_names = extension_param_names(stage, kind);
    const bool settings_only = spec.extension_settings_only();
    auto check = [&](const std::string& element, SourceLocation loc, bool settings, const std::string& map_key = {}) {
      return check_extension_element(kind, param_names, element, loc, settings, map_key);
    };
    std::vector<std::string> names, settings;
    bool ok = true;
    if (node.IsMap() && !settings_only) {
      for (auto it = node.begin(); it != node.end(); ++it) {
        const YAML::Node& key = it->first;
        const YAML::Node& body = it->second;
        if (!key.IsScalar()) {
          error(at(key), "node '" + node_name_ + "': a " + noun + " is named by a word, got " + kind_name(key));
          ok = false;
          continue;
        }
        const std::string name = key.Scalar();
        if (!check(name, at(key), false)) {
          ok = false;
          continue;
        }
        names.push_back(name);
        if (body.IsNull()) continue;
        if (!body.IsMap()) {
          error(at(body), "node '" + node_name_ + "': the parameters of " + noun + " '" + name +
                              "' are a map PARAM: VALUE (or {} for its defaults), got " + kind_name(body));
          ok = false;
          continue;
        }
        for (auto p = body.begin(); p != body.end(); ++p) {
          const std::string param = p->first.IsScalar() ? p->first.Scalar() : std::string();
          std::optional<std::string> value;
          if (p->second.IsScalar()) {
            value = substituted(p->second);
          } else if (p->second.IsSequence()) {
            std::string list = "[";
            for (const auto& item : p->second) {
              const auto text = item.IsScalar() ? substituted(item) : std::nullopt;
              if (!text) {
                if (!item.IsScalar())
                  error(at(item), "node '" + node_name_ + "': " + noun + " parameter '" + name + "." + param +
                                      "': a list element must be a value, got " + kind_name(item));
                list.clear();
                break;
              }
              list += (list.size() > 1 ? ", " : "") + *text;
            }
            if (!list.empty()) value = list + "]";
          } else {
            error(at(p->second), "node '" + node_name_ + "': " + noun + " parameter '" + name + "." + param +
                                     "' must be a value or a list, got " + kind_name(p->second));
          }
          if (!value) {
            ok = false;
            continue;
          }
          // An unknown parameter is the key's mistake; a bad value, the value's.
          const ExtensionSpec* ext = registry_.find_extension(kind, name);
          const bool known = ext && std::any_of(ext->params.begin(), ext->params.end(),
                                                [&](const ParamSpec& s) { return s.name() == param; });
          const std::string setting = name + "." + param + "=" + *value;
          if (!check(setting, at(known ? p->second : p->first), true, name + "." + param)) {
            ok = false;
            continue;
          }
          settings.push_back(setting);
        }
      }
    } else {
      auto v = convert(spec, node);
      if (!v) return std::nullopt;
      const auto& elements = std::get<std::vector<std::string>>(*v);
      for (std::size_t i = 0; i < elements.size(); ++i) {
        const SourceLocation loc = node.IsSequence() && i < node.size() ? at(node[i]) : at(node);
        if (!check(elements[i], loc, settings_only)) {
          ok = false;
          continue;
        }
        (settings_only || elements[i].find('=') != std::string::npos ? settings : names).push_back(elements[i]);
      }
    }
    if (!ok) return std::nullopt;
    // What no single element shows: an extension selected twice, a parameter set twice.
    try {
      parse_extension_settings(registry_, kind, names, settings, param_names);
    } catch (const ConfigError& e) {
      error(at(node), "node '" + node_name_ + "': " + e.what());
      return std::nullopt;
    }
    names.insert(names.end(), settings.begin(), settings.end());
    return ParamValue{std::move(names)};
  }

  std::optional<ParamValue> convert(const ParamSpec& spec, const YAML::Node& node) {
    const SourceLocation loc = at(node);
    const ParamType type = spec.type();
    const bool is_list = type == ParamType::kIntList || type == ParamType::kRealList || type == ParamType::kStringList;
    if (node.IsMap() || (!is_list && node.IsSequence())) {
      error(loc, "parameter '" + spec.name() + "' must be of type " + to_string(type) + ", got " + kind_name(node));
      return std::nullopt;
    }
    if (!is_list) {
      if (node.IsNull()) {
        if (type == ParamType::kString || type == ParamType::kPath || type == ParamType::kArtifact)
          return ParamValue{std::string()};
        error(loc, "parameter '" + spec.name() + "' has no value (expected " + to_string(type) + ")");
        return std::nullopt;
      }
      std::string text = node.Scalar();
      bool from_cli = false;
      if (!substitute(node, text, from_cli)) return std::nullopt;
      return convert_scalar(spec, type, node, std::move(text), from_cli);
    }
    // Lists: a YAML sequence, or a scalar that is (after substitution) a flow list.
    YAML::Node seq = node;
    if (node.IsScalar()) {
      std::string text = node.Scalar();
      bool from_cli = false;
      if (!substitute(node, text, from_cli)) return std::nullopt;
      try {
        // (text from --set or an argument: ",x" would make yaml-cpp loop for ever)
        if (yaml_parser_hang_at(text).line == 0) seq = YAML::Load(text);
      } catch (const YAML::Exception&) {
        seq = YAML::Node();
      }
      if (!seq.IsSequence()) {
        error(loc, "parameter '" + spec.name() + "' must be a list (" + to_string(type) + "), got '" + text + "'");
        return std::nullopt;
      }
    } else if (node.IsNull()) {
      seq = YAML::Node(YAML::NodeType::Sequence);
    }
    const ParamType element = type == ParamType::kIntList    ? ParamType::kInt
                              : type == ParamType::kRealList ? ParamType::kReal
                                                             : ParamType::kString;
    ParamListBuilder list;
    bool ok = true;
    for (const auto& item : seq) {
      // Elements of a list that came from substituted text have no position of
      // their own: report them at the parameter.
      const YAML::Node& where = node.IsScalar() ? node : item;
      if (!item.IsScalar()) {
        error(at(where), "parameter '" + spec.name() + "': list elements must be scalars, got " + kind_name(item));
        ok = false;
        continue;
      }
      std::string text = item.Scalar();
      bool from_cli = false;
      if (node.IsSequence() && !substitute(item, text, from_cli)) {
        ok = false;
        continue;
      }
      auto v = convert_scalar(spec, element, where, text, from_cli);
      if (!v) {
        ok = false;
        continue;
      }
      if (auto problem = spec.check_element(*v)) {
        error(at(where), "node '" + node_name_ + "': " + *problem);
        ok = false;
        continue;
      }
      list.add(*v);
    }
    if (!ok) return std::nullopt;
    return list.value(type);
  }

  void parse_nodes(const YAML::Node& root) {
    YAML::Node nodes = root["nodes"];
    if (!nodes || nodes.IsNull()) {
      error(nodes ? at(nodes) : SourceLocation{1, 1}, "the pipeline has no 'nodes'");
      return;
    }
    if (!nodes.IsMap()) {
      error(at(nodes), "'nodes' must be a map of name: {type: STAGE_TYPE, params: {...}}");
      return;
    }
    std::set<std::string> seen;
    for (auto it = nodes.begin(); it != nodes.end(); ++it) {
      PipelineNode n;
      n.name = scalar_text(it->first);
      n.location = at(it->first);
      if (!seen.insert(n.name).second) continue;  // duplicate already reported
      if (!is_identifier(n.name)) error(n.location, "node name '" + n.name + "' must be letters, digits and '_'");
      const YAML::Node body = it->second;  // a copy: the iterator yields a temporary
      if (!body.IsMap()) {
        error(at(body).line ? at(body) : n.location, "node '" + n.name + "' must be {type: STAGE_TYPE, params: {...}}");
        index_.emplace(n.name, static_cast<int>(pipeline_.nodes.size()));
        pipeline_.nodes.push_back(std::move(n));
        continue;
      }
      check_keys(body, {"type", "params"}, "key of node '" + n.name + "'");
      YAML::Node type = body["type"];
      if (!type || !type.IsScalar()) {
        error(type ? at(type) : n.location, "node '" + n.name + "' needs 'type: STAGE_TYPE'");
      } else {
        n.type = type.Scalar();
        n.stage = registry_.find(n.type);
        if (!n.stage)
          error(at(type),
                "unknown stage type '" + n.type + "'" + did_you_mean(n.type, registry_.type_names()) +
                    " (see `mspipe plugins`; plugins are searched in the build's plugin folder, then in each folder of "
                    "MSPIPE_PLUGIN_PATH, colon-separated)");
      }
      if (n.stage) parse_params(n, body["params"]);
      index_.emplace(n.name, static_cast<int>(pipeline_.nodes.size()));
      pipeline_.nodes.push_back(std::move(n));
    }
  }

  // The node's index by name in constant time (Pipeline::node_index scans: a
  // file of 60k nodes took 20 s to validate).
  int index_of(const std::string& name) const {
    const auto it = index_.find(name);
    return it == index_.end() ? -1 : it->second;
  }

  void parse_params(PipelineNode& n, const YAML::Node& params) {
    const StageSpec& spec = n.stage->spec;
    n.params = Params(spec.params());
    std::vector<std::string> names;
    for (const auto& p : spec.params()) names.push_back(p.name());
    std::set<std::string> given;
    if (params && !params.IsNull()) {
      if (!params.IsMap()) {
        error(at(params), "'params' of node '" + n.name + "' must be a map");
        return;
      }
      for (auto it = params.begin(); it != params.end(); ++it) {
        const std::string key = scalar_text(it->first);
        const ParamSpec* ps = spec.find_param(key);
        if (!ps) {
          error(at(it->first), "stage " + spec.type() + " has no parameter '" + key + "'" + did_you_mean(key, names) +
                                   " (see `mspipe inspect " + spec.type() + "`)");
          continue;
        }
        given.insert(key);
        node_name_ = n.name;
        auto v = ps->extension_kind().empty() ? convert(*ps, it->second) : convert_extensions(spec, *ps, it->second);
        if (!v) continue;
        if (auto problem = ps->check(*v)) {
          std::string message = *problem;
          if (!ps->unit_text().empty()) message += " (unit: " + ps->unit_text() + ")";
          error(at(it->second), "node '" + n.name + "': " + message);
          continue;
        }
        n.params.set(key, std::move(*v));
      }
    }
    for (const auto& p : spec.params()) {
      if (p.required() && !given.count(p.name()))
        error(n.location, "node '" + n.name + "': missing required parameter '" + p.name() + "' (" +
                              to_string(p.type()) + (p.help_text().empty() ? "" : ": " + p.help_text()) + ")");
      // Defaults of path parameters resolve against the pipeline file too.
      if (!given.count(p.name()) && p.type() == ParamType::kPath && p.has_default()) {
        const std::string& d = std::get<std::string>(p.default_value());
        if (!d.empty() && fs::path(d).is_relative())
          n.params.set(p.name(), (pipeline_dir_ / d).lexically_normal().string());
      }
    }
  }

  void parse_edges(const YAML::Node& edges) {
    if (!edges || edges.IsNull()) return;
    if (!edges.IsSequence()) {
      error(at(edges), "'edges' must be a list of 'node.port -> node.port'");
      return;
    }
    for (const auto& e : edges) {
      const SourceLocation loc = at(e);
      if (!e.IsScalar()) {
        error(loc, "an edge is written 'node.port -> node.port', got " + std::string(kind_name(e)));
        continue;
      }
      const std::string text = e.Scalar();
      const auto arrow = text.find("->");
      auto split = [](const std::string& endpoint, std::string& node, std::string& port) {
        const auto dot = endpoint.find('.');
        if (dot == std::string::npos) return false;
        node = trimmed(endpoint.substr(0, dot));
        port = trimmed(endpoint.substr(dot + 1));
        return !node.empty() && !port.empty();
      };
      PipelineEdge edge;
      edge.location = loc;
      if (arrow == std::string::npos || !split(trimmed(text.substr(0, arrow)), edge.from_node, edge.from_port) ||
          !split(trimmed(text.substr(arrow + 2)), edge.to_node, edge.to_port)) {
        error(loc, "malformed edge '" + text + "': write 'node.port -> node.port'");
        continue;
      }
      const bool from_ok = resolve_endpoint(edge, loc, true);
      const bool to_ok = resolve_endpoint(edge, loc, false);
      if (from_ok && to_ok)
        pipeline_.edges.push_back(std::move(edge));
      else if (to_ok)
        attempted_inputs_.insert({edge.to, edge.to_index});
    }
  }

  bool resolve_endpoint(PipelineEdge& edge, SourceLocation loc, bool is_from) {
    const std::string& node = is_from ? edge.from_node : edge.to_node;
    const std::string& port = is_from ? edge.from_port : edge.to_port;
    const int index = index_of(node);
    if (index < 0) {
      std::vector<std::string> names;
      for (const auto& n : pipeline_.nodes) names.push_back(n.name);
      error(loc, "edge refers to unknown node '" + node + "'" + did_you_mean(node, names));
      // A typo of a node name: that node's input counts as attempted (no second error for it).
      const int meant = index_of(closest_match(node, names));
      if (!is_from && meant >= 0 && pipeline_.nodes[meant].stage) {
        const int p = pipeline_.nodes[meant].stage->spec.input_index(port);
        if (p >= 0) attempted_inputs_.insert({meant, p});
      }
      return false;
    }
    const PipelineNode& n = pipeline_.nodes[index];
    if (!n.stage) return false;  // unknown type: already reported
    const StageSpec& spec = n.stage->spec;
    const auto& ports = is_from ? spec.outputs() : spec.inputs();
    const int p = is_from ? spec.output_index(port) : spec.input_index(port);
    if (p < 0) {
      std::vector<std::string> names;
      for (const auto& x : ports) names.push_back(x.name);
      std::string hint = did_you_mean(port, names);
      const bool other_side = is_from ? spec.input_index(port) >= 0 : spec.output_index(port) >= 0;
      if (other_side)
        hint += std::string(" ('") + port + "' is an " + (is_from ? "input" : "output") + " of " + node + ")";
      std::string list;
      for (const auto& x : names) list += (list.empty() ? "" : ", ") + x;
      error(loc, "node '" + node + "' (" + spec.type() + ") has no " + (is_from ? "output" : "input") + " '" + port +
                     "'" + hint + "; its " + (is_from ? "outputs" : "inputs") + ": " + (list.empty() ? "none" : list));
      return false;
    }
    (is_from ? edge.from : edge.to) = index;
    (is_from ? edge.from_index : edge.to_index) = p;
    return true;
  }

  void check_graph() {
    auto& nodes = pipeline_.nodes;
    auto& edges = pipeline_.edges;
    // One producer per input.
    std::map<std::pair<int, int>, const PipelineEdge*> feeding;
    for (const auto& e : edges) {
      auto [it, inserted] = feeding.emplace(std::make_pair(e.to, e.to_index), &e);
      if (!inserted)
        error(e.location, "input " + e.to_node + "." + e.to_port + " is already fed by " + it->second->from_node + "." +
                              it->second->from_port + " (line " + std::to_string(it->second->location.line) +
                              "): an input takes one edge");
    }
    // Required inputs connected.
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (!nodes[i].stage) continue;
      const auto& inputs = nodes[i].stage->spec.inputs();
      for (std::size_t p = 0; p < inputs.size(); ++p)
        if (!inputs[p].optional() && !feeding.count({static_cast<int>(i), static_cast<int>(p)}) &&
            !attempted_inputs_.count({static_cast<int>(i), static_cast<int>(p)}))
          error(nodes[i].location, "node '" + nodes[i].name + "': required input '" + inputs[p].name + "' (" +
                                       inputs[p].type + ") is not connected");
    }
    // Topological order (Kahn, file order among ready nodes, so it is stable):
    // the ready nodes in a min-heap and each node's outgoing edges listed once,
    // O((nodes + edges) log nodes) instead of a rescan of all nodes and edges per node.
    std::vector<int> indegree(nodes.size(), 0);
    std::vector<std::vector<int>> successors(nodes.size());
    for (const auto& e : edges) {
      ++indegree[e.to];
      successors[e.from].push_back(e.to);
    }
    std::priority_queue<int, std::vector<int>, std::greater<int>> ready;
    for (std::size_t i = 0; i < nodes.size(); ++i)
      if (indegree[i] == 0) ready.push(static_cast<int>(i));
    std::vector<int> order;
    std::vector<bool> placed(nodes.size(), false);
    while (!ready.empty()) {
      const int next = ready.top();
      ready.pop();
      placed[next] = true;
      order.push_back(next);
      for (const int to : successors[next])
        if (--indegree[to] == 0) ready.push(to);
    }
    if (order.size() < nodes.size()) report_cycle(placed);
    pipeline_.topological_order = order;

    // Resolve same_as output types in order, then check every edge's types.
    for (auto& n : nodes)
      if (n.stage)
        for (const auto& o : n.stage->spec.outputs()) n.output_types.push_back(o.type);
    for (int i : order) {
      PipelineNode& n = nodes[i];
      if (!n.stage) continue;
      const auto& outputs = n.stage->spec.outputs();
      for (std::size_t o = 0; o < outputs.size(); ++o) {
        if (outputs[o].same_as.empty()) continue;
        const int in = n.stage->spec.input_index(outputs[o].same_as);
        auto f = feeding.find({i, in});
        if (in >= 0 && f != feeding.end())
          n.output_types[o] = nodes[f->second->from].output_types[f->second->from_index];
      }
    }
    for (const auto& e : edges) {
      const std::string& produced = nodes[e.from].output_types[e.from_index];
      const std::string& wanted = nodes[e.to].stage->spec.inputs()[e.to_index].type;
      if (produced != kAnyType && wanted != kAnyType && produced != wanted)
        error(e.location, "type mismatch: " + e.from_node + "." + e.from_port + " produces " + produced + " but " +
                              e.to_node + "." + e.to_port + " takes " + wanted);
    }
  }

  void report_cycle(const std::vector<bool>& placed) {
    // Every node left unplaced by Kahn's algorithm has an unplaced predecessor,
    // so walking backwards from any of them must come round to a cycle.
    const auto& edges = pipeline_.edges;
    int current = -1;
    for (std::size_t i = 0; i < placed.size() && current < 0; ++i)
      if (!placed[i]) current = static_cast<int>(i);
    // The first edge (in file order) into each unplaced node from an unplaced one.
    std::map<int, const PipelineEdge*> into;
    for (const auto& e : edges)
      if (!placed[e.to] && !placed[e.from]) into.emplace(e.to, &e);
    std::vector<const PipelineEdge*> back;  // edges walked, newest last
    std::map<int, std::size_t> seen{{current, 0}};
    while (true) {
      const auto found = into.find(current);
      const PipelineEdge* step = found == into.end() ? nullptr : found->second;
      if (!step) break;  // cannot happen: see above
      back.push_back(step);
      current = step->from;
      if (auto s = seen.find(current); s != seen.end()) {
        // back[s->second .. end) is the cycle, walked against its direction.
        std::vector<const PipelineEdge*> cycle(back.begin() + static_cast<std::ptrdiff_t>(s->second), back.end());
        std::reverse(cycle.begin(), cycle.end());
        const PipelineEdge* first = *std::min_element(
            cycle.begin(), cycle.end(), [](auto* a, auto* b) { return a->location.line < b->location.line; });
        const auto start = std::find(cycle.begin(), cycle.end(), first);
        std::rotate(cycle.begin(), start, cycle.end());
        std::string text = cycle.front()->from_node;
        for (const auto* e : cycle) text += " -> " + e->to_node;
        error(first->location, "the edges form a cycle: " + text);
        return;
      }
      seen[current] = back.size();
    }
    error({}, "the edges form a cycle");
  }

  std::string file_;
  std::unordered_map<std::string, int> index_;  // node name -> index in pipeline_.nodes
  std::vector<std::string> source_lines_;
  std::string node_name_;                                // the node whose parameters are being converted
  std::map<std::string, SourceLocation> declared_args_;  // every argument of 'args', where it is declared
  std::string cli_arg_;  // the --set argument that the value being converted starts with
  // Inputs named by an edge that is wrong on its other end: not reported again as unconnected.
  std::set<std::pair<int, int>> attempted_inputs_;
  fs::path pipeline_dir_;
  const PipelineOverrides& overrides_;
  const Registry& registry_;
  Diagnostics& diags_;
  Pipeline pipeline_;
};

struct ValueEmitter {
  YAML::Emitter& out;
  void operator()(std::monostate) const { out << YAML::Null; }
  void operator()(bool b) const { out << b; }
  void operator()(std::int64_t i) const { out << static_cast<long long>(i); }
  void operator()(double d) const { out << d; }
  void operator()(const std::string& s) const { out << s; }
  template <class T>
  void operator()(const std::vector<T>& list) const {
    out << YAML::Flow << YAML::BeginSeq;
    for (const auto& x : list) {
      if constexpr (std::is_same_v<T, std::int64_t>)
        out << static_cast<long long>(x);
      else
        out << x;
    }
    out << YAML::EndSeq;
  }
};

void emit_value(YAML::Emitter& out, const ParamValue& v) { std::visit(ValueEmitter{out}, v); }

}  // namespace

Pipeline parse_pipeline(const std::string& text, const fs::path& file, const PipelineOverrides& overrides,
                        const Registry& registry, Diagnostics& diags) {
  return Parser(file, overrides, registry, diags).parse(text);
}

fs::path mspipe_data_dir() {
  if (const char* env = std::getenv("MSPIPE_DATA"); env != nullptr && env[0] != '\0') return fs::path(env);
  std::error_code ec;
  const fs::path exe = fs::canonical("/proc/self/exe", ec);
  if (ec) return fs::path("share") / "mspipe";
  return exe.parent_path().parent_path() / "share" / "mspipe";
}

Pipeline load_pipeline(const fs::path& file, const PipelineOverrides& overrides, const Registry& registry,
                       Diagnostics& diags) {
  // With the reason (no such file, permission denied, a folder, an I/O
  // error): "cannot read" alone leaves the user guessing.
  auto unreadable = [&](int err) {
    diags.error(file.string(), {},
                "cannot read the pipeline file: " + std::string(err ? std::strerror(err) : "read error"));
    Pipeline p;
    p.file = file;
    return p;
  };
  errno = 0;
  std::ifstream in(file, std::ios::binary);
  if (!in) return unreadable(errno);
  std::error_code ec;
  if (fs::is_directory(file, ec)) return unreadable(EISDIR);
  std::string text;
  char buf[65536];
  errno = 0;
  while (in.read(buf, sizeof buf) || in.gcount() > 0) text.append(buf, static_cast<std::size_t>(in.gcount()));
  if (in.bad()) return unreadable(errno);
  return parse_pipeline(text, file, overrides, registry, diags);
}

std::string resolved_yaml(const Pipeline& p) {
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << YAML::BeginMap;
  out << YAML::Key << "mspipe" << YAML::Value << kPipelineFormatVersion;
  if (!p.description.empty()) out << YAML::Key << "description" << YAML::Value << p.description;
  if (!p.args.empty()) {
    out << YAML::Key << "args" << YAML::Value << YAML::BeginMap;
    for (const auto& a : p.args) {
      out << YAML::Key << a.name << YAML::Value << YAML::Flow << YAML::BeginMap;
      out << YAML::Key << "default" << YAML::Value << a.value;
      if (!a.help.empty()) out << YAML::Key << "help" << YAML::Value << a.help;
      out << YAML::EndMap;
    }
    out << YAML::EndMap;
  }
  out << YAML::Key << "nodes" << YAML::Value << YAML::BeginMap;
  for (const auto& n : p.nodes) {
    out << YAML::Key << n.name << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "type" << YAML::Value << n.type;
    out << YAML::Key << "params" << YAML::Value << YAML::BeginMap;
    if (n.stage)
      for (const auto& spec : n.stage->spec.params()) {
        auto it = n.params.values().find(spec.name());
        if (it == n.params.values().end() || std::holds_alternative<std::monostate>(it->second)) continue;
        out << YAML::Key << spec.name() << YAML::Value;
        emit_value(out, it->second);
      }
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndMap;
  out << YAML::Key << "edges" << YAML::Value << YAML::BeginSeq;
  for (const auto& e : p.edges) out << (e.from_node + "." + e.from_port + " -> " + e.to_node + "." + e.to_port);
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string graph_text(const Pipeline& p) {
  std::ostringstream os;
  os << "pipeline " << p.name;
  if (!p.description.empty()) os << ": " << p.description;
  os << "\nnodes (in execution order):\n";
  for (int i : p.topological_order) os << "  " << p.nodes[i].name << "  [" << p.nodes[i].type << "]\n";
  os << "edges:\n";
  for (const auto& e : p.edges)
    os << "  " << e.from_node << "." << e.from_port << " -> " << e.to_node << "." << e.to_port << "  ("
       << p.nodes[e.from].output_types[e.from_index] << ")\n";
  return os.str();
}

std::string graph_dot(const Pipeline& p) {
  std::ostringstream os;
  os << "digraph \"" << p.name << "\" {\n  rankdir=LR;\n  node [shape=box, style=rounded, fontname=\"Helvetica\"];\n";
  for (const auto& n : p.nodes) os << "  \"" << n.name << "\" [label=\"" << n.name << "\\n" << n.type << "\"];\n";
  for (const auto& e : p.edges)
    os << "  \"" << e.from_node << "\" -> \"" << e.to_node << "\" [label=\"" << e.from_port << " -> " << e.to_port
       << "\\n"
       << p.nodes[e.from].output_types[e.from_index] << "\", fontsize=10];\n";
  os << "}\n";
  return os.str();
}

}  // namespace mspipe
