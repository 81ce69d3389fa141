#include "mspipe/runtime/yaml_checks.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <map>
#include <sstream>
#include <unordered_map>
#include <vector>

namespace mspipe {

SourceLocation yaml_location(const YAML::Mark& mark) {
  if (mark.is_null()) return {};
  return {mark.line + 1, mark.column + 1};
}

SourceLocation yaml_location(const YAML::Node& node) { return yaml_location(node.Mark()); }

const char* yaml_kind_name(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "a scalar";
    default:
      return "an undefined value";
  }
}

namespace {

struct StructureWalk {
  const std::string& file;
  Diagnostics& diagnostics;
  const std::string& duplicate_what;
  std::vector<YAML::Node> ancestors;
  // Visited collections by start position (a node reached again through an
  // alias keeps its mark); Node::is decides among those at one position. A
  // plain list scanned per node made 60k nodes take 20 s.
  std::unordered_map<int, std::vector<YAML::Node>> visited;

  void error(SourceLocation loc, std::string message) { diagnostics.error(file, loc, std::move(message)); }

  bool walk(const YAML::Node& node) {
    if (!node.IsMap() && !node.IsSequence()) return true;
    for (const auto& a : ancestors)
      if (a.is(node)) {
        error(yaml_location(node), "a YAML alias refers to a node that contains it");
        return false;
      }
    auto& same_place = visited[node.Mark().pos];
    for (const auto& v : same_place)
      if (v.is(node)) return true;
    same_place.push_back(node);
    ancestors.push_back(node);
    bool ok = true;
    if (node.IsMap()) {
      std::map<std::string, SourceLocation> seen;
      for (auto it = node.begin(); it != node.end() && ok; ++it) {
        if (!it->first.IsScalar()) {
          error(yaml_location(it->first),
                "map keys must be plain names, got " + std::string(yaml_kind_name(it->first)));
          ok = false;
          break;
        }
        const std::string key = it->first.Scalar();
        auto [pos, inserted] = seen.emplace(key, yaml_location(it->first));
        if (!inserted)
          error(yaml_location(it->first), "duplicate " + duplicate_what + " '" + key + "' (first defined at line " +
                                              std::to_string(pos->second.line) + ")");
        const YAML::Node value = it->second;
        ok = walk(value);
      }
    } else {
      for (const auto& child : node) {
        const YAML::Node c = child;
        ok = walk(c);
        if (!ok) break;
      }
    }
    ancestors.pop_back();
    return ok;
  }
};

}  // namespace

bool check_yaml_structure(const YAML::Node& root, const std::string& file, Diagnostics& diagnostics,
                          const std::string& duplicate_what) {
  StructureWalk w{file, diagnostics, duplicate_what, {}, {}};
  return w.walk(root);
}

namespace {

// Walks the start of each document (the file's start, and after each '---'):
// blank, comment and directive lines, then anchors, tags and quoted scalars.
// A ',' there, outside any flow collection, is where yaml-cpp hangs; with
// `quoted_root`, so is a quoted scalar that is no key (not followed by ':').
SourceLocation document_start_problem_at(const std::string& text, bool quoted_root) {
  int line = 1;
  std::size_t i = 0;
  bool at_start = true;
  while (i < text.size()) {
    const std::size_t end = std::min(text.find('\n', i), text.size());
    std::size_t k = i;
    if (text.compare(i, 3, "---") == 0 && (i + 3 == end || text[i + 3] == ' ' || text[i + 3] == '\t')) {
      at_start = true;
      k = i + 3;
    } else if (text.compare(i, 3, "...") == 0) {
      at_start = true;
      k = end;
    }
    if (at_start) {
      auto skip_blanks = [&] {
        while (k < end && (text[k] == ' ' || text[k] == '\t' || text[k] == '\r')) ++k;
      };
      skip_blanks();
      const bool empty = k == end || text[k] == '#' || (k == i && text[k] == '%');
      if (!empty) {
        // Anchors and tags, then at most one quoted scalar.
        while (k < end && (text[k] == '&' || text[k] == '!')) {
          while (k < end && text[k] != ' ' && text[k] != '\t' && text[k] != ',') ++k;
          skip_blanks();
        }
        // Quoted scalars one after another ('""""x""', found by fuzzing) each end a document to yaml-cpp.
        const std::size_t first_quote = k;
        while (k < end && (text[k] == '"' || text[k] == '\'')) {
          const char q = text[k++];
          while (k < end && !(text[k] == q && (q == '\'' || text[k - 1] != '\\'))) ++k;
          if (k < end) ++k;
          skip_blanks();
        }
        if (k < end && text[k] == ',') return {line, static_cast<int>(k - i) + 1};
        if (quoted_root && k > first_quote && !(k < end && text[k] == ':'))
          return {line, static_cast<int>(first_quote - i) + 1};
        at_start = false;
      }
    }
    i = end + 1;
    ++line;
  }
  return {0, 0};
}

}  // namespace

namespace {

// Remembers where the last document started; nothing else of the events.
class DocumentStart : public YAML::EventHandler {
 public:
  YAML::Mark mark;
  void OnDocumentStart(const YAML::Mark& m) override { mark = m; }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

}  // namespace

SourceLocation yaml_parser_hang_at(const std::string& text) {
  // yaml-cpp 0.7's document loop (what LoadAll runs) emits an empty document
  // for a token that cannot start one (a ',' after a complete top-level value)
  // without consuming it, and so starts the next document at the same token,
  // for ever. Walking the documents with a handler that keeps no nodes finds
  // that token in one pass, whatever comes before it ('- a\n,' and '[a]\n,'
  // passed an earlier check of the documents' first lines, found by fuzzing).
  std::istringstream in(text);
  YAML::Parser parser(in);
  DocumentStart start;
  int previous = -1;
  try {
    while (parser.HandleNextDocument(start)) {
      if (start.mark.pos == previous) return yaml_location(start.mark);
      previous = start.mark.pos;
    }
  } catch (const YAML::Exception&) {
    // A syntax error before any such token: the real load reports it.
  }
  return {0, 0};
}

SourceLocation yaml_quoted_root_at(const std::string& text) {
  const SourceLocation comma = document_start_problem_at(text, false);
  const SourceLocation quoted = document_start_problem_at(text, true);
  return comma.line > 0 && (quoted.line == 0 || comma.line < quoted.line) ? SourceLocation{} : quoted;
}

}  // namespace mspipe
