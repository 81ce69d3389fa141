#include "mspipe/io/opencv_storage.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <opencv2/core.hpp>

#include "mspipe/error.hpp"
#include "mspipe/runtime/yaml_checks.hpp"

namespace mspipe {

namespace {

// `line` for a message: control and non-ASCII bytes as \xNN, at most 60 characters.
std::string shown(const std::string& line) {
  std::string out;
  for (const char ch : line) {
    if (out.size() >= 60) return out + "...";
    const auto u = static_cast<unsigned char>(ch);
    if (u >= 0x20 && u < 0x7f) {
      out += ch;
    } else {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    }
  }
  return out;
}

// One YAML node as JSON for OpenCV's JSON parser. OpenCV 4.6's YAML parser
// dies (SIGSEGV, std::length_error, reads before its buffer) on some bad
// files (found by fuzzing), so YAML is parsed by yaml-cpp, which names line
// and column, and OpenCV only ever sees the canonical JSON written here: keys
// of the characters OpenCV's own writer allows, numbers it reads back exactly,
// strings with the escapes every JSON reader knows.
class JsonOfYaml {
 public:
  JsonOfYaml(const std::filesystem::path& file, std::size_t max_bytes) : file_(file), max_bytes_(max_bytes) {}

  std::string root(const YAML::Node& root) {
    if (root.IsNull()) return "{}";
    if (!root.IsMap())
      throw DataError(file_.string(), line_of(root),
                      std::string("its top level is ") + (root.IsSequence() ? "a list" : "a single value") +
                          ", not keys and values (e.g. 'camera_matrix: ...')");
    value(root, 0);
    return std::move(out_);
  }

 private:
  static int line_of(const YAML::Node& n) { return yaml_location(n).line; }

  void put(const std::string& s) {
    out_ += s;
    // Aliases repeat what they name: a few lines can stand for gigabytes.
    if (out_.size() > max_bytes_)
      throw DataError(file_.string(), "expands to more than " + std::to_string(max_bytes_ >> 20) +
                                          " MB of values (anchors and aliases repeated?)");
  }

  void string_value(const YAML::Node& n) {
    std::string s = "\"";
    for (const char ch : n.Scalar()) {
      const auto u = static_cast<unsigned char>(ch);
      if (ch == '"' || ch == '\\') {
        s += '\\';
        s += ch;
      } else if (ch == '\n') {
        s += "\\n";
      } else if (ch == '\t') {
        s += "\\t";
      } else if (u < 0x20 || u == 0x7f) {
        throw DataError(file_.string(), line_of(n), "a control character in the text '" + shown(n.Scalar()) + "'");
      } else {
        s += ch;
      }
    }
    put(s + "\"");
  }

  // A plain scalar that is a number becomes one; 'x', '1.5a', '0x10', 'nan' stay text, as in OpenCV.
  void scalar(const YAML::Node& n) {
    const std::string& t = n.Scalar();
    static const std::regex integer("[-+]?[0-9]+"), real("[-+]?([0-9]+(\\.[0-9]*)?|\\.[0-9]+)([eE][-+]?[0-9]+)?");
    static const std::regex special("[-+]?\\.(inf|Inf|INF)|\\.(nan|NaN|NAN)");
    if (n.Tag() != "?" || t.empty() || t.size() > 64) return string_value(n);  // quoted or tagged: text
    if (std::regex_match(t, special)) throw DataError(file_.string(), line_of(n), "'" + t + "' is not a finite number");
    if (std::regex_match(t, integer)) {
      errno = 0;
      const long long v = std::strtoll(t.c_str(), nullptr, 10);
      if (errno == 0 && v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max())
        return put(std::to_string(v));
    } else if (!std::regex_match(t, real)) {
      return string_value(n);
    }
    const double v = std::strtod(t.c_str(), nullptr);  // an integer beyond OpenCV's int is a real
    if (!std::isfinite(v)) throw DataError(file_.string(), line_of(n), "'" + t + "' is beyond a double's range");
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%.17g", v);
    std::string s = buffer;
    if (s.find_first_of(".e") == std::string::npos) s += ".0";  // OpenCV tells reals by '.' or 'e'
    put(s);
  }

  void key(const YAML::Node& k) {
    if (!k.IsScalar())
      throw DataError(file_.string(), line_of(k), std::string("a key must be a word, not ") + yaml_kind_name(k));
    const std::string& t = k.Scalar();
    // What OpenCV's writer allows, and '.' (settings files such as ORB-SLAM's
    // 'Camera.fx' are read by OpenCV); an empty key or one of other bytes is
    // what made its YAML parser fail.
    const bool valid = !t.empty() && t.size() <= 256 && std::all_of(t.begin(), t.end(), [](char ch) {
      return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == ' ' || ch == '.';
    });
    if (!valid)
      throw DataError(file_.string(), line_of(k),
                      "key '" + shown(t) + "' is not a name OpenCV reads (letters, digits, '_', '-', '.' and spaces)");
    put("\"" + t + "\": ");
  }

  void value(const YAML::Node& n, int depth) {
    if (depth > 64) throw DataError(file_.string(), line_of(n), "nested more than 64 levels deep");
    switch (n.Type()) {
      case YAML::NodeType::Map: {
        put("{");
        bool first = true;
        // OpenCV knows a matrix by its tag (YAML) or its "type_id" key (JSON).
        const std::string& tag = n.Tag();
        for (const char* type : {"opencv-matrix", "opencv-nd-matrix"})
          if (tag.size() >= std::strlen(type) &&
              tag.compare(tag.size() - std::strlen(type), std::string::npos, type) == 0) {
            put(std::string("\"type_id\": \"") + type + "\"");
            first = false;
          }
        std::map<std::string, int> seen;  // key -> its line
        for (const auto& kv : n) {
          if (kv.second.IsNull()) continue;  // 'key:' with no value is no key, as OpenCV reads it
          if (kv.first.IsScalar()) {
            const auto [it, fresh] = seen.emplace(kv.first.Scalar(), line_of(kv.first));
            if (!fresh)
              throw DataError(file_.string(), line_of(kv.first),
                              "key '" + shown(kv.first.Scalar()) + "' appears twice (first at line " +
                                  std::to_string(it->second) + ")");
          }
          if (!first) put(", ");
          first = false;
          key(kv.first);
          value(kv.second, depth + 1);
        }
        put("}");
        return;
      }
      case YAML::NodeType::Sequence: {
        put("[");
        bool first = true;
        for (const auto& item : n) {
          if (!first) put(", ");
          first = false;
          if (item.IsNull())
            put("\"\"");
          else
            value(item, depth + 1);
        }
        put("]");
        return;
      }
      case YAML::NodeType::Scalar:
        return scalar(n);
      default:
        return put("\"\"");
    }
  }

  const std::filesystem::path& file_;
  std::size_t max_bytes_;
  std::string out_;
};

// `text` (YAML or JSON, without a byte-order mark) as the JSON OpenCV reads.
std::string json_of_yaml(const std::filesystem::path& file, std::string text) {
  // OpenCV's own files start with "%YAML:1.0", which is no YAML directive; the
  // line is blanked (line numbers stay).
  if (text.compare(0, 5, "%YAML") == 0) text.replace(0, std::min(text.find('\n'), text.size()), "");
  if (const SourceLocation at = yaml_parser_hang_at(text); at.line > 0)
    throw DataError(file.string(), at.line, "column " + std::to_string(at.column) + ": a ',' where a value belongs");
  if (const SourceLocation at = yaml_quoted_root_at(text); at.line > 0)
    throw DataError(file.string(), at.line,
                    "column " + std::to_string(at.column) + ": the top level is a quoted text, not keys and values");
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    const SourceLocation at = yaml_location(e.mark);
    const std::string where = at.column > 0 ? "column " + std::to_string(at.column) + ": " : "";
    if (at.line > 0) throw DataError(file.string(), at.line, "not valid YAML: " + where + e.msg);
    throw DataError(file.string(), "not valid YAML: " + e.msg);
  }
  return JsonOfYaml(file, 16 * text.size() + (1u << 20)).root(root);
}

}  // namespace

void open_file_storage(cv::FileStorage& fs, const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DataError(file.string(), std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  // OpenCV reads XML by its first bytes (after a byte-order mark); YAML and JSON go through yaml-cpp.
  if (text.compare(0, 3, "\xef\xbb\xbf") == 0) text.erase(0, 3);
  const std::size_t start = std::min(text.find_first_not_of(" \t\r\n"), text.size());
  const bool xml = text.compare(start, 5, "<?xml") == 0;
  // XML forbids NUL characters, and OpenCV 4.6's XML parser reads through a
  // null pointer on some (a declaration padded with NULs, found by fuzzing).
  if (const std::size_t nul = text.find('\0'); xml && nul != std::string::npos)
    throw DataError(file.string(), static_cast<int>(std::count(text.begin(), text.begin() + nul, '\n')) + 1,
                    "a NUL byte (offset " + std::to_string(nul) + "): not an XML text file");
  if (!xml) text = json_of_yaml(file, std::move(text));
  try {
    if (xml ? !fs.open(file.string(), cv::FileStorage::READ)
            : !fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_JSON))
      throw DataError(file.string(), "cannot open");
    // Every reader looks keys up (fs["key"]), which OpenCV asserts on a root
    // that is not a map (a list or a single value, found by fuzzing).
    const cv::FileNode root = fs.root();
    if (!root.isMap() && !root.isNone())
      throw DataError(file.string(), std::string("its top level is ") + (root.isSeq() ? "a list" : "a single value") +
                                         ", not keys and values (e.g. 'camera_matrix: ...')");
  } catch (const cv::Exception& e) {
    throw DataError(file.string(), std::string("unreadable: ") + e.what());
  } catch (const DataError&) {
    throw;
  } catch (const std::exception& e) {  // what OpenCV's parsers let through (std::length_error, std::bad_alloc)
    throw DataError(file.string(), std::string("unreadable (OpenCV's parser failed: ") + e.what() + ")");
  }
}

void check_matrix_node(const cv::FileNode& node, const std::filesystem::path& file, const std::string& key) {
  if (!node.isMap()) return;
  for (const char* dim : {"rows", "cols"})
    if (!node[dim].isInt())
      throw DataError(file.string(),
                      "key '" + key + "': " + dim + " must be an integer" + (node[dim].empty() ? " (missing)" : ""));
  const std::int64_t rows = static_cast<int>(node["rows"]), cols = static_cast<int>(node["cols"]);
  const std::int64_t values = node["data"].isSeq() ? static_cast<std::int64_t>(node["data"].size()) : 0;
  if (rows < 0 || cols < 0 || rows * cols > values)
    throw DataError(file.string(), "key '" + key + "': " + std::to_string(rows) + " x " + std::to_string(cols) +
                                       " declared, but its data holds " + std::to_string(values) + " values");
}

}  // namespace mspipe
