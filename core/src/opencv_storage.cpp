#include "mspipe/io/opencv_storage.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "mspipe/error.hpp"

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

// The key starting at `at` of `line` (up to its ':' and the rest of the word), for a message.
std::string key_at(const std::string& line, std::size_t at) {
  const std::size_t end = line.find_first_of(" \t,}", at + 1);
  std::string key = line.substr(at, end == std::string::npos ? std::string::npos : end - at);
  if (key.size() > 1 && key.back() == ':') key.pop_back();
  return key;
}

// OpenCV's YAML parser (persistence_yml.cpp, parseKey) takes a key as the text
// up to the first ':' and then steps back over the spaces before that ':'.
// When the key is empty, a ':' first on its line (after the indentation and
// any "- ") or after '{' or ',' inside a flow map, it steps back past the
// key's start: a negative length (std::length_error), or a read before its
// line buffer. Refused here, with the line.
void check_yaml_keys(const std::filesystem::path& file, const std::string& text) {
  std::vector<char> flow;  // open '{' and '[' (flow collections may span lines)
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    auto refuse = [&](std::size_t at) {
      throw DataError(file.string(), number,
                      "key '" + shown(key_at(line, at)) + "' starts with ':' (an empty key, which OpenCV's YAML " +
                          "parser cannot read): '" + shown(line) + "'");
    };
    std::size_t i = line.find_first_not_of(' ');
    while (i != std::string::npos && line[i] == '-' && i + 1 < line.size() && line[i + 1] == ' ')
      i = line.find_first_not_of(' ', i + 1);
    if (i == std::string::npos) continue;
    if (line[i] == ':') refuse(i);
    char quote = 0;
    for (std::size_t j = i; j < line.size(); ++j) {
      const char ch = line[j];
      if (quote) {
        if (ch == '\\' && quote == '"')
          ++j;
        else if (ch == quote)
          quote = 0;
        continue;
      }
      if (ch == '"' || ch == '\'') {
        quote = ch;
      } else if (ch == '#' && (j == 0 || line[j - 1] == ' ')) {
        break;  // a comment to the end of the line
      } else if (ch == '{' || ch == '[') {
        flow.push_back(ch);
      } else if ((ch == '}' || ch == ']') && !flow.empty()) {
        flow.pop_back();
      }
      if ((ch == '{' || ch == ',') && !flow.empty() && flow.back() == '{') {
        const std::size_t k = line.find_first_not_of(' ', j + 1);
        if (k != std::string::npos && k > j + 1 && line[k] == ':') refuse(k);
      }
    }
  }
}

}  // namespace

void open_file_storage(cv::FileStorage& fs, const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DataError(file.string(), std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  // OpenCV reads by content: XML and JSON by their first bytes (after a BOM), YAML otherwise.
  std::size_t start = text.compare(0, 3, "\xef\xbb\xbf") == 0 ? 3 : 0;
  start = std::min(text.find_first_not_of(" \t\r\n", start), text.size());
  if (text.compare(start, 5, "<?xml") != 0 && text.compare(start, 1, "{") != 0) check_yaml_keys(file, text);
  try {
    if (!fs.open(file.string(), cv::FileStorage::READ)) throw DataError(file.string(), "cannot open");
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
