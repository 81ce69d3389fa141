// Model file checks (see model_file_check.hpp). The whole file is read once
// into memory (models are at most some hundred MB) and walked with a cursor;
// every count is checked against the bytes left before anything is iterated,
// so a header claiming billions of items fails at once.
#include "model_file_check.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

#include "mspipe/error.hpp"

namespace mspipe::registration {

std::string printable(const std::string& text, std::size_t max) {
  std::string out;
  for (std::size_t i = 0; i < text.size() && out.size() < max; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  if (out.size() >= max) out += "...";
  return out;
}

namespace {

namespace fs = std::filesystem;

// A cursor over the file's bytes with the helpers every format needs.
class Cursor {
 public:
  Cursor(fs::path path, std::string data) : path_(std::move(path)), data_(std::move(data)) {}

  std::size_t pos() const { return pos_; }
  std::size_t left() const { return data_.size() - pos_; }
  bool at_end() const { return pos_ >= data_.size(); }
  const std::string& data() const { return data_; }
  void skip(std::size_t n) { pos_ += n; }

  // 1-based line of byte `at` (errors only: linear).
  int line_of(std::size_t at) const {
    return 1 + static_cast<int>(std::count(data_.begin(), data_.begin() + std::min(at, data_.size()), '\n'));
  }
  // Past a binary header, places are byte offsets: line numbers would count newline bytes of the data.
  void set_binary() { binary_from_ = pos_; }
  [[noreturn]] void fail(const std::string& reason) const { fail_at(pos_, reason); }
  [[noreturn]] void fail_at(std::size_t at, const std::string& reason) const {
    if (at >= binary_from_) throw DataError(path_.string(), reason + " (at byte " + std::to_string(at) + ")");
    throw DataError(path_.string(), line_of(at), reason);
  }
  [[noreturn]] void fail_file(const std::string& reason) const { throw DataError(path_.string(), reason); }

  // The next line without its end ("\n" or "\r\n"); false at the end of the file.
  bool line(std::string& out) {
    if (at_end()) return false;
    const std::size_t end = data_.find('\n', pos_);
    const std::size_t stop = end == std::string::npos ? data_.size() : end;
    out.assign(data_, pos_, stop - pos_);
    if (!out.empty() && out.back() == '\r') out.pop_back();
    pos_ = end == std::string::npos ? data_.size() : end + 1;
    return true;
  }
  void skip_space() {
    while (!at_end() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
  }
  // The next whitespace-separated token; empty at the end of the file.
  std::string token() {
    skip_space();
    const std::size_t start = pos_;
    while (!at_end() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    return data_.substr(start, pos_ - start);
  }
  // The rest of the current line, trimmed, after a token.
  std::string rest_of_line() {
    std::string out;
    line(out);
    const auto b = out.find_first_not_of(" \t");
    return b == std::string::npos ? std::string() : out.substr(b);
  }
  // `what` declares more items of at least `item_bytes` each than the bytes left can hold.
  [[noreturn]] void too_many(const std::string& what, std::size_t item_bytes) const {
    fail(what + " needs at least " + std::to_string(item_bytes) + " bytes each, the file has " +
         std::to_string(left()) + " bytes left (truncated, or a wrong count in the header)");
  }
  void need_bytes(std::size_t n, const std::string& what) const {
    if (n > left())
      fail(what + " needs " + std::to_string(n) + " bytes but the file has " + std::to_string(left()) +
           " left (truncated, or a wrong count in the header)");
  }

 private:
  fs::path path_;
  std::string data_;
  std::size_t pos_ = 0;
  std::size_t binary_from_ = std::string::npos;
};

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path.string(), std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw DataError(path.string(), "read error");
  return ss.str();
}

std::vector<std::string> split(const std::string& line) {
  std::istringstream ss(line);
  std::vector<std::string> out;
  for (std::string t; ss >> t;) out.push_back(t);
  return out;
}

// A non-negative integer that fills the whole token.
std::optional<std::uint64_t> parse_count(const std::string& s) {
  if (s.empty() || s.size() > 19 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  return std::stoull(s);
}
bool is_number(const std::string& s) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}
bool is_integer(const std::string& s) {
  if (s.empty()) return false;
  char* end = nullptr;
  std::strtoll(s.c_str(), &end, 10);
  return end == s.c_str() + s.size();
}

// Refuses control bytes in a line of a text format (a binary file given the
// wrong extension, or a corrupted one), saying where.
void text_line_only(const Cursor& c, std::size_t at, const std::string& line, const std::string& format) {
  for (const char ch : line) {
    const auto u = static_cast<unsigned char>(ch);
    if ((u < 0x20 && u != '\t') || u == 0x7f)
      c.fail_at(at, "binary bytes in " + format + " text: '" + printable(line) + "'");
  }
}

// ---------------------------------------------------------------- PLY
struct PlyProperty {
  std::string name;
  int size = 0;        // bytes of a scalar, or of the list's items
  int count_size = 0;  // > 0: a list with a count of this many bytes
  bool is_float = false;
};
struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

int ply_type_size(const std::string& t, bool& is_float) {
  static const std::map<std::string, int> sizes = {{"char", 1},  {"int8", 1},    {"uchar", 1},  {"uint8", 1},
                                                   {"short", 2}, {"int16", 2},   {"ushort", 2}, {"uint16", 2},
                                                   {"int", 4},   {"int32", 4},   {"uint", 4},   {"uint32", 4},
                                                   {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = sizes.find(t);
  is_float = t == "float" || t == "float32" || t == "double" || t == "float64";
  return it == sizes.end() ? 0 : it->second;
}

std::uint64_t read_uint(const char* p, int size, bool big_endian) {
  std::uint64_t v = 0;
  for (int i = 0; i < size; ++i) {
    const auto b = static_cast<unsigned char>(p[big_endian ? i : size - 1 - i]);
    v = (v << 8) | b;
  }
  return v;
}

ModelFileCounts check_ply(Cursor& c) {
  std::string line;
  if (!c.line(line) || line != "ply") c.fail_file("not a PLY file (the first line is not 'ply')");
  std::string format;
  std::vector<PlyElement> elements;
  bool ended = false;
  // `start`: where the header line began, for its line number in messages.
  for (std::size_t start = c.pos(); c.line(line); start = c.pos()) {
    const std::size_t at = c.pos();
    text_line_only(c, at, line, "PLY header");
    const auto t = split(line);
    if (t.empty() || t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "end_header") {
      ended = true;
      break;
    }
    if (t[0] == "format") {
      // Once, before the elements: VTK's reader freed a wild pointer on a second format line and
      // elements declared twice (found by fuzzing).
      if (!format.empty()) c.fail_at(start, "a second PLY format line '" + printable(line) + "'");
      if (!elements.empty()) c.fail_at(start, "the PLY format line comes after an element");
      // Version 1.0 only: VTK's reader segfaults on a garbled version ('1\xff.0', found by fuzzing).
      if (t.size() != 3 || (t[1] != "ascii" && t[1] != "binary_little_endian" && t[1] != "binary_big_endian") ||
          (t[2] != "1.0" && t[2] != "1"))
        c.fail_at(start, "bad PLY format line '" + printable(line) +
                             "' (ascii, binary_little_endian or binary_big_endian, version 1.0)");
      format = t[1];
    } else if (t[0] == "element") {
      const auto n = t.size() == 3 ? parse_count(t[2]) : std::nullopt;
      if (!n) c.fail_at(start, "bad PLY element line '" + printable(line) + "' (element NAME COUNT)");
      for (const auto& e : elements)
        if (e.name == t[1]) c.fail_at(start, "PLY element '" + printable(t[1]) + "' declared twice");
      elements.push_back({t[1], *n, {}});
    } else if (t[0] == "property") {
      if (elements.empty()) c.fail_at(start, "PLY property before any element");
      PlyProperty p;
      bool f = false;
      if (t.size() == 5 && t[1] == "list") {
        bool cf = false;
        p.count_size = ply_type_size(t[2], cf);
        p.size = ply_type_size(t[3], f);
        p.name = t[4];
        if (!p.count_size || cf || !p.size) c.fail_at(start, "bad PLY list property '" + printable(line) + "'");
      } else if (t.size() == 3) {
        p.size = ply_type_size(t[1], f);
        p.name = t[2];
        if (!p.size) c.fail_at(start, "unknown PLY property type '" + printable(t[1]) + "'");
      } else {
        c.fail_at(start, "bad PLY property line '" + printable(line) + "'");
      }
      p.is_float = f;
      // PCL's reader asserts (aborting the process) on a list of ints among a vertex's properties (found by fuzzing).
      if (p.count_size && elements.back().name == "vertex")
        c.fail_at(start, "PLY element 'vertex' declares the list property '" + printable(p.name) +
                             "' (lists belong to faces)");
      // VTK's reader segfaults on 'x y x' (found by fuzzing): one name, one property.
      for (const auto& q : elements.back().properties)
        if (q.name == p.name)
          c.fail_at(start, "PLY element '" + printable(elements.back().name) + "' declares property '" +
                               printable(p.name) + "' twice");
      elements.back().properties.push_back(p);
    } else {
      c.fail_at(start, "unknown PLY header line '" + printable(line) + "'");
    }
  }
  if (!ended) c.fail_file("PLY header without end_header (truncated or not a PLY file)");
  if (format.empty()) c.fail_file("PLY header without a format line");

  ModelFileCounts counts;
  bool has_xyz = false;
  for (const auto& e : elements) {
    if (e.name == "vertex") {
      counts.vertices = e.count;
      int found = 0;
      for (const auto& p : e.properties) found += !p.count_size && (p.name == "x" || p.name == "y" || p.name == "z");
      has_xyz = found == 3;
    }
    if (e.name == "face") counts.faces = e.count;
  }
  if (!has_xyz) c.fail_file("PLY file without a vertex element with x, y and z properties");

  const bool binary = format != "ascii", big = format == "binary_big_endian";
  if (binary) c.set_binary();
  for (const auto& e : elements) {
    const std::string what = "element " + e.name + " (" + std::to_string(e.count) + " declared)";
    if (binary) {
      std::size_t fixed = 0;
      bool lists = false;
      for (const auto& p : e.properties) {
        fixed += p.count_size ? p.count_size : p.size;
        lists = lists || p.count_size;
      }
      // The smallest possible size first: a huge count fails here, not after a long walk.
      if (fixed && e.count > c.left() / fixed) c.too_many(what, fixed);
      if (!lists) {
        c.need_bytes(e.count * fixed, what);
        c.skip(e.count * fixed);
        continue;
      }
      for (std::uint64_t i = 0; i < e.count; ++i)
        for (const auto& p : e.properties) {
          if (!p.count_size) {
            c.need_bytes(p.size, what + ", item " + std::to_string(i));
            c.skip(p.size);
            continue;
          }
          c.need_bytes(p.count_size, what + ", item " + std::to_string(i));
          const std::uint64_t n = read_uint(c.data().data() + c.pos(), p.count_size, big);
          c.skip(p.count_size);
          c.need_bytes(n * p.size, what + ", item " + std::to_string(i));
          c.skip(n * p.size);
        }
    } else {
      // One line per item, at least two bytes each ("0\n").
      if (e.count > c.left() / 2 + 1)
        c.fail(what + " cannot fit in the " + std::to_string(c.left()) + " bytes left (wrong count in the header?)");
      for (std::uint64_t i = 0; i < e.count; ++i) {
        std::string row;
        c.skip_space();
        const std::size_t at = c.pos();
        if (!c.line(row))
          c.fail_at(at, what + ": the file ends after " + std::to_string(i) + " (truncated, or a wrong count)");
        text_line_only(c, at, row, "PLY");
        const auto v = split(row);
        std::size_t k = 0;
        for (const auto& p : e.properties) {
          if (k >= v.size()) c.fail_at(at, e.name + " " + std::to_string(i) + ": too few values");
          if (!is_number(v[k]))
            c.fail_at(at, e.name + " " + std::to_string(i) + ": '" + printable(v[k]) + "' is not a number");
          if (p.count_size) {
            const auto n = parse_count(v[k]);
            if (!n || *n > v.size())
              c.fail_at(at, e.name + " " + std::to_string(i) + ": bad list length '" + printable(v[k]) + "'");
            k += *n;
          }
          ++k;
        }
        if (k != v.size())
          c.fail_at(at, e.name + " " + std::to_string(i) + ": expected " + std::to_string(k) + " values, found " +
                            std::to_string(v.size()));
        for (const auto& s : v)
          if (!is_number(s))
            c.fail_at(at, e.name + " " + std::to_string(i) + ": '" + printable(s) + "' is not a number");
      }
    }
  }
  if (binary ? !c.at_end() : (c.skip_space(), !c.at_end()))
    c.fail(std::to_string(c.left()) + " bytes after the last declared element (the header's counts are too small?)");
  return counts;
}

// ---------------------------------------------------------------- PCD
ModelFileCounts check_pcd(Cursor& c) {
  std::vector<std::string> fields, types;
  std::vector<std::uint64_t> sizes, per_field;
  std::optional<std::uint64_t> width, height, points;
  std::string data;
  std::string line;
  while (c.line(line)) {
    const std::size_t at = c.pos();
    text_line_only(c, at, line, "PCD header");
    const auto t = split(line);
    if (t.empty() || t[0][0] == '#') continue;
    const std::vector<std::string> values(t.begin() + 1, t.end());
    auto counts_of = [&](std::vector<std::uint64_t>& out) {
      for (const auto& v : values) {
        const auto n = parse_count(v);
        if (!n) c.fail("bad PCD " + t[0] + " value '" + printable(v) + "'");
        out.push_back(*n);
      }
    };
    auto one = [&]() {
      const auto n = values.size() == 1 ? parse_count(values[0]) : std::nullopt;
      if (!n) c.fail("bad PCD " + t[0] + " line '" + printable(line) + "'");
      return *n;
    };
    if (t[0] == "VERSION" || t[0] == "VIEWPOINT") continue;
    if (t[0] == "FIELDS" || t[0] == "COLUMNS")
      fields = values;
    else if (t[0] == "SIZE")
      counts_of(sizes);
    else if (t[0] == "TYPE")
      types = values;
    else if (t[0] == "COUNT")
      counts_of(per_field);
    else if (t[0] == "WIDTH")
      width = one();
    else if (t[0] == "HEIGHT")
      height = one();
    else if (t[0] == "POINTS")
      points = one();
    else if (t[0] == "DATA") {
      if (values.size() != 1) c.fail("bad PCD DATA line '" + printable(line) + "'");
      data = values[0];
      break;
    } else {
      c.fail_at(at, "not a PCD header line: '" + printable(line) + "'");
    }
  }
  if (data.empty()) c.fail_file("not a PCD file (no DATA line in its header)");
  if (fields.empty() || sizes.size() != fields.size() || types.size() != fields.size())
    c.fail_file("PCD header: FIELDS, SIZE and TYPE must list the same number of fields");
  if (per_field.empty()) per_field.assign(fields.size(), 1);
  if (per_field.size() != fields.size()) c.fail_file("PCD header: COUNT must list one value per field");
  if (!width) c.fail_file("PCD header without WIDTH");
  if (!height) height = 1;
  if (!points) points = *width * *height;
  if (*height && *width > UINT64_MAX / *height) c.fail_file("PCD header: WIDTH x HEIGHT overflows");
  if (*points != *width * *height)
    c.fail_file("PCD header: POINTS " + std::to_string(*points) + " is not WIDTH x HEIGHT " +
                std::to_string(*width * *height));
  std::uint64_t point_size = 0, values_per_point = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const bool ok_size = sizes[i] == 1 || sizes[i] == 2 || sizes[i] == 4 || sizes[i] == 8;
    if (!ok_size || (types[i] != "F" && types[i] != "I" && types[i] != "U") || (types[i] == "F" && sizes[i] < 4))
      c.fail_file("PCD header: field '" + printable(fields[i]) + "' has type " + printable(types[i]) + " size " +
                  std::to_string(sizes[i]));
    if (per_field[i] == 0 || per_field[i] > 1000000)
      c.fail_file("PCD header: bad COUNT of '" + printable(fields[i]) + "'");
    point_size += sizes[i] * per_field[i];
    values_per_point += per_field[i];
  }
  const auto has = [&](const char* f) { return std::find(fields.begin(), fields.end(), f) != fields.end(); };
  if (!has("x") || !has("y") || !has("z")) c.fail_file("PCD file without x, y and z fields");

  ModelFileCounts counts;
  counts.vertices = *points;
  const std::string what = "the " + std::to_string(*points) + " points the header declares";
  if (data == "ascii") {
    if (*points > c.left() / 2 + 1)
      c.fail(what + " cannot fit in the " + std::to_string(c.left()) + " bytes left (wrong count in the header?)");
    for (std::uint64_t i = 0; i < *points; ++i) {
      c.skip_space();
      const std::size_t at = c.pos();
      std::string row;
      if (!c.line(row)) c.fail_at(at, "the file ends after " + std::to_string(i) + " of " + what);
      text_line_only(c, at, row, "PCD");
      const auto v = split(row);
      if (v.size() != values_per_point)
        c.fail_at(at, "point " + std::to_string(i) + ": expected " + std::to_string(values_per_point) +
                          " values, found " + std::to_string(v.size()));
      for (const auto& s : v)
        if (!is_number(s)) c.fail_at(at, "point " + std::to_string(i) + ": '" + printable(s) + "' is not a number");
    }
    c.skip_space();
    if (!c.at_end()) c.fail("data after " + what + " (the header's count is too small?)");
  } else if (data == "binary") {
    c.set_binary();
    if (point_size && *points > c.left() / point_size) c.too_many(what, point_size);
    c.need_bytes(*points * point_size, what);
    if (c.left() != *points * point_size)
      c.fail(std::to_string(c.left() - *points * point_size) + " bytes after " + what +
             " (the header's count is too small?)");
  } else if (data == "binary_compressed") {
    c.set_binary();
    c.need_bytes(8, "the compressed block's sizes");
    const std::uint64_t compressed = read_uint(c.data().data() + c.pos(), 4, false);
    const std::uint64_t raw = read_uint(c.data().data() + c.pos() + 4, 4, false);
    c.skip(8);
    if (raw != *points * point_size)
      c.fail("the compressed block holds " + std::to_string(raw) + " bytes, " + what + " need " +
             std::to_string(*points * point_size));
    c.need_bytes(compressed, "the compressed block");
  } else {
    c.fail_file("PCD DATA must be ascii, binary or binary_compressed, not '" + printable(data) + "'");
  }
  return counts;
}

// ---------------------------------------------------------------- OBJ
// What VTK 9.1's vtkOBJReader (behind pcl::io::loadPolygonFile) does not
// check, found by fuzzing and probed under valgrind:
// - a texture coordinate index ('f 1/9 ...' with fewer 'vt' lines, 0, or a
//   negative one reaching before the first) is written through into the
//   heap (vtkDataArray::SetTuple2 past its end: the heap corruption ASan saw);
//   a normal index past the 'vn' lines is read past the array (made-up normals);
// - a number it cannot read as a float ('nan', '0x10', '1e39') becomes 0 or
//   FLT_MAX without an error: made-up coordinates;
// - a line longer than its fgets buffer (0x40000 bytes with the '\n') is split
//   and its tail read as a statement of its own (a comment's tail a face).
// Every reference is checked against the lines read so far (as the format
// defines relative indices), every corner of a face has the same form.
constexpr std::size_t kVtkObjLineBytes = 0x40000 - 1;

// A number VTK's OBJ reader (istream >> float) reads as written: decimal, finite, within float range.
bool is_obj_number(const std::string& s) {
  if (!is_number(s) || s.find_first_not_of("0123456789+-.eE") != std::string::npos) return false;
  const double v = std::strtod(s.c_str(), nullptr);
  return std::isfinite(v) && std::fabs(v) <= static_cast<double>(std::numeric_limits<float>::max());
}

// One corner of an f, l or p statement: "v", "v/vt", "v//vn" or "v/vt/vn".
struct ObjCorner {
  long long v = 0, vt = 0, vn = 0;
  bool has_vt = false, has_vn = false;
};
std::optional<ObjCorner> parse_corner(const std::string& token) {
  std::vector<std::string> parts(1);
  for (const char ch : token) {
    if (ch == '/')
      parts.emplace_back();
    else
      parts.back() += ch;
  }
  auto index = [](const std::string& s, long long& out) {
    if (!is_integer(s) || s.size() > 19) return false;
    out = std::strtoll(s.c_str(), nullptr, 10);
    return true;
  };
  ObjCorner c;
  if (parts.size() > 3 || !index(parts[0], c.v)) return std::nullopt;
  c.has_vt = parts.size() == 2 || (parts.size() == 3 && !parts[1].empty());
  c.has_vn = parts.size() == 3;
  if (c.has_vt && !index(parts[1], c.vt)) return std::nullopt;
  if (c.has_vn && !index(parts[2], c.vn)) return std::nullopt;
  return c;
}

ModelFileCounts check_obj(Cursor& c) {
  static const char* known[] = {"v",   "vt",    "vn",       "vp",       "f",          "l",        "p",
                                "g",   "o",     "s",        "usemtl",   "mtllib",     "maplib",   "usemap",
                                "lod", "bevel", "c_interp", "d_interp", "shadow_obj", "trace_obj"};
  ModelFileCounts counts;
  long long texture_coords = 0, normals = 0;
  // Whether a face corner names a normal or texture coordinate other than its
  // vertex's: only then does VTK copy vertices per corner; otherwise it hands
  // the 'vn' array over as one normal per vertex (PCL then reads one per vertex).
  bool per_corner = false;
  std::string line;
  while (!c.at_end()) {
    const std::size_t at = c.pos();
    c.line(line);
    if (c.pos() - at > kVtkObjLineBytes)
      c.fail_at(at, "line of " + std::to_string(c.pos() - at) + " bytes: VTK's OBJ reader splits lines longer than " +
                        std::to_string(kVtkObjLineBytes) + " bytes and reads the rest as another statement");
    text_line_only(c, at, line, "OBJ");
    const auto t = split(line);
    if (t.empty() || t[0][0] == '#') continue;
    if (std::find(std::begin(known), std::end(known), t[0]) == std::end(known))
      c.fail_at(at, "not an OBJ statement: '" + printable(line) + "'");
    if (t[0] == "v" || t[0] == "vn" || t[0] == "vt") {
      if (t[0] != "vt" && t.size() < 4) c.fail_at(at, t[0] + " needs 3 coordinates: '" + printable(line) + "'");
      for (std::size_t i = 1; i < t.size(); ++i)
        if (!is_obj_number(t[i]))
          c.fail_at(at, "'" + printable(t[i]) + "' is not a number VTK's OBJ reader reads as written " +
                            "(decimal, within float range)");
      if (t[0] == "v") ++counts.vertices;
      if (t[0] == "vn") ++normals;
      if (t[0] == "vt") ++texture_coords;
    } else if (t[0] == "f" || t[0] == "l" || t[0] == "p") {
      if (t.size() < (t[0] == "f" ? 4u : 2u)) c.fail_at(at, "too few corners: '" + printable(line) + "'");
      const long long n = static_cast<long long>(counts.vertices);
      // A reference must name a line read so far: k in 1..count, or -count..-1 counted back from the last.
      auto check = [&](long long k, long long count, const char* what, const char* statement,
                       const std::string& token) {
        if (k == 0 || k > count || k < -count)
          c.fail_at(at, std::string(what) + " reference " + std::to_string(k) + " out of range in '" +
                            printable(token) + "' (" + std::to_string(count) + " '" + statement + "' lines so far)");
      };
      std::optional<ObjCorner> first;
      for (std::size_t i = 1; i < t.size(); ++i) {
        const auto corner = parse_corner(t[i]);
        if (!corner) c.fail_at(at, "bad vertex reference '" + printable(t[i]) + "' (v, v/vt, v//vn or v/vt/vn)");
        check(corner->v, n, "vertex", "v", t[i]);
        if (corner->has_vt) check(corner->vt, texture_coords, "texture coordinate", "vt", t[i]);
        if (corner->has_vn) check(corner->vn, normals, "normal", "vn", t[i]);
        if (!first) first = corner;
        const auto resolved = [](long long k, long long count) { return k < 0 ? count + k + 1 : k; };
        if (t[0] == "f" &&
            ((corner->has_vt && corner->vt != corner->v &&
              resolved(corner->vt, texture_coords) != resolved(corner->v, n)) ||
             (corner->has_vn && corner->vn != corner->v && resolved(corner->vn, normals) != resolved(corner->v, n))))
          per_corner = true;
        if (corner->has_vt != first->has_vt || corner->has_vn != first->has_vn)
          c.fail_at(at, "corners of different forms in one statement: '" + printable(t[1]) + "' and '" +
                            printable(t[i]) + "'");
      }
      if (t[0] == "f") ++counts.faces;
    }
  }
  if (counts.vertices == 0) c.fail_file("OBJ file without vertices ('v' lines)");
  // Found by fuzzing: 4 'v', 1 'vn' and no face: PCL read normals past VTK's array.
  if (!per_corner && normals > 0 && normals < static_cast<long long>(counts.vertices))
    c.fail_file(std::to_string(normals) + " 'vn' lines for " + std::to_string(counts.vertices) +
                " 'v' lines, and no face names its normals apart from its vertices: VTK would take them as one " +
                "normal per vertex, and the reader would read past the last");
  return counts;
}

// ---------------------------------------------------------------- STL
// VTK's STL reader does not go by the size: it reads a file as binary when 5 %
// or more of its first 256 bytes are not text (vtksys DetectFileType), and
// then allocates the triangle count of bytes 80-83, whatever the file's size
// (6.5 GB for a 371-byte "solid" file with binary bytes in its name, found by
// fuzzing). So a file is accepted only when VTK would read it the way it was
// checked: binary of exactly 84 + 50 n bytes, or ASCII text throughout.
bool vtk_reads_stl_as_binary(const std::string& d) {
  const std::size_t n = std::min<std::size_t>(d.size(), 256);
  std::size_t text = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto u = static_cast<unsigned char>(d[i]);
    if ((u >= 0x20 && u <= 0x7f) || u == '\n' || u == '\r' || u == '\t') ++text;
  }
  return n > 0 && static_cast<double>(n - text) / static_cast<double>(n) >= 0.05;
}

ModelFileCounts check_stl(Cursor& c) {
  const std::string& d = c.data();
  ModelFileCounts counts;
  if (d.size() >= 84) {
    const std::uint64_t n = read_uint(d.data() + 80, 4, false);
    if (84 + 50 * n == d.size()) {
      if (n == 0) c.fail_file("binary STL without triangles");
      if (!vtk_reads_stl_as_binary(d))
        c.fail_file("binary STL by its size (" + std::to_string(n) +
                    " triangles), but its first 256 bytes are text: VTK's reader would parse it as ASCII");
      counts.faces = n;
      counts.vertices = 3 * n;
      return counts;
    }
  }
  // Not binary by its size: it must be ASCII, "solid NAME / facet normal ... / endsolid".
  const auto first = d.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || d.compare(first, 5, "solid") != 0) {
    if (d.size() >= 84)
      c.fail_file("neither a binary STL (its header counts " + std::to_string(read_uint(d.data() + 80, 4, false)) +
                  " triangles: " + std::to_string(84 + 50 * std::uint64_t(read_uint(d.data() + 80, 4, false))) +
                  " bytes, the file has " + std::to_string(d.size()) + ") nor an ASCII STL ('solid ...')");
    c.fail_file("not an STL file (" + std::to_string(d.size()) + " bytes, no 'solid' line)");
  }
  for (std::size_t at = 0, end = 0; at < d.size(); at = end + 1) {
    end = std::min(d.find('\n', at), d.size());
    std::string text = d.substr(at, end - at);
    if (!text.empty() && text.back() == '\r') text.pop_back();
    text_line_only(c, at, text, "ASCII STL");
  }
  if (vtk_reads_stl_as_binary(d))
    c.fail_file(
        "ASCII STL whose first 256 bytes are 5 % or more non-ASCII: VTK's reader would read it as binary, "
        "with the triangle count of bytes 80-83 (" +
        (d.size() >= 84 ? std::to_string(read_uint(d.data() + 80, 4, false)) : std::string("past the end")) + ")");
  std::string line;
  c.line(line);
  auto expect = [&](const char* word) {
    const std::size_t at = (c.skip_space(), c.pos());
    const std::string t = c.token();
    if (t != word) c.fail_at(at, std::string("ASCII STL: expected '") + word + "', found '" + printable(t) + "'");
  };
  auto numbers = [&](int n) {
    for (int i = 0; i < n; ++i) {
      const std::size_t at = (c.skip_space(), c.pos());
      const std::string t = c.token();
      if (!is_number(t)) c.fail_at(at, "ASCII STL: '" + printable(t) + "' is not a number");
    }
  };
  while (true) {
    const std::size_t at = (c.skip_space(), c.pos());
    const std::string t = c.token();
    if (t == "endsolid") {
      c.rest_of_line();
      c.skip_space();
      if (c.at_end()) break;
      expect("solid");  // another solid follows
      c.rest_of_line();
      continue;
    }
    if (t != "facet")
      c.fail_at(at, "ASCII STL: expected 'facet' or 'endsolid', found '" + printable(t) + "'" +
                        (t.empty() ? " (truncated)" : ""));
    expect("normal");
    numbers(3);
    expect("outer");
    expect("loop");
    for (int k = 0; k < 3; ++k) {
      expect("vertex");
      numbers(3);
    }
    expect("endloop");
    expect("endfacet");
    ++counts.faces;
  }
  if (counts.faces == 0) c.fail_file("ASCII STL without facets");
  counts.vertices = 3 * counts.faces;
  return counts;
}

// ---------------------------------------------------------------- legacy VTK
int vtk_type_size(const std::string& t) {
  static const std::map<std::string, int> sizes = {
      {"bit", 0},          {"unsigned_char", 1}, {"char", 1},          {"unsigned_short", 2}, {"short", 2},
      {"unsigned_int", 4}, {"int", 4},           {"unsigned_long", 8}, {"long", 8},           {"float", 4},
      {"double", 8},       {"vtktypeint64", 8},  {"vtktypeuint64", 8}, {"vtkidtype", 8}};
  const auto it = sizes.find(t);
  return it == sizes.end() ? -1 : it->second;
}

class VtkWalker {
 public:
  explicit VtkWalker(Cursor& c) : c_(c) {}

  ModelFileCounts walk() {
    std::string line;
    c_.line(line);
    if (line.rfind("# vtk DataFile Version", 0) != 0)
      c_.fail_file("not a legacy VTK file (the first line is not '# vtk DataFile Version ...')");
    version5_ = line.find("Version 5") != std::string::npos;
    if (!c_.line(line)) c_.fail_file("legacy VTK file ends after its first line");  // the title
    const std::size_t mode_at = c_.pos();
    std::string mode = c_.token();
    std::transform(mode.begin(), mode.end(), mode.begin(), [](unsigned char ch) { return std::toupper(ch); });
    if (mode != "ASCII" && mode != "BINARY")
      c_.fail_at(mode_at, "legacy VTK: the third line must be ASCII or BINARY, not '" + printable(mode) + "'");
    binary_ = mode == "BINARY";
    c_.rest_of_line();
    if (binary_) c_.set_binary();
    const std::size_t ds_at = (c_.skip_space(), c_.pos());
    if (c_.token() != "DATASET") c_.fail_at(ds_at, "legacy VTK: expected 'DATASET POLYDATA'");
    const std::string kind = c_.token();
    if (kind != "POLYDATA")
      c_.fail_at(ds_at, "legacy VTK: DATASET " + printable(kind) + " is not supported (POLYDATA)");
    c_.rest_of_line();

    bool points = false;
    while (true) {
      c_.skip_space();
      if (c_.at_end()) break;
      const std::size_t at = c_.pos();
      const std::string key = c_.token();
      if (key == "POINTS") {
        if (points) c_.fail_at(at, "legacy VTK: a second POINTS section (VTK would read one, this check the other)");
        const auto n = count_token(key);
        const std::string type = type_token(key);
        c_.rest_of_line();
        values(n, 3, type, "POINTS");
        counts_.vertices = n;
        points = true;
      } else if (key == "VERTICES" || key == "LINES" || key == "POLYGONS" || key == "TRIANGLE_STRIPS") {
        if (!points) c_.fail_at(at, "legacy VTK: " + key + " before POINTS");
        cells(key);
      } else if (key == "POINT_DATA" || key == "CELL_DATA") {
        const auto n = count_token(key);
        c_.rest_of_line();
        const std::uint64_t want = key == "POINT_DATA" ? counts_.vertices : total_cells_;
        if (n != want)
          c_.fail_at(at, "legacy VTK: " + key + " " + std::to_string(n) + " but the file has " + std::to_string(want) +
                             (key == "POINT_DATA" ? " points" : " cells"));
        tuples_ = n;
      } else if (key == "FIELD") {
        c_.token();  // name
        const auto arrays = count_token(key);
        c_.rest_of_line();
        for (std::uint64_t i = 0; i < arrays; ++i) field_array();
      } else if (key == "METADATA") {
        metadata();
      } else if (key == "SCALARS" || key == "VECTORS" || key == "NORMALS" || key == "TEXTURE_COORDINATES" ||
                 key == "TENSORS" || key == "TENSORS6" || key == "COLOR_SCALARS" || key == "LOOKUP_TABLE") {
        attribute(at, key);
      } else {
        c_.fail_at(at, "legacy VTK: unknown section '" + printable(key) + "'");
      }
    }
    if (!points) c_.fail_file("legacy VTK file without POINTS");
    return counts_;
  }

 private:
  std::uint64_t count_token(const std::string& key) {
    const std::size_t at = (c_.skip_space(), c_.pos());
    const std::string t = c_.token();
    const auto n = parse_count(t);
    if (!n) c_.fail_at(at, "legacy VTK: bad count '" + printable(t) + "' after " + key);
    return *n;
  }
  std::string type_token(const std::string& key) {
    const std::size_t at = (c_.skip_space(), c_.pos());
    const std::string t = c_.token();
    if (vtk_type_size(t) < 0) c_.fail_at(at, "legacy VTK: unsupported data type '" + printable(t) + "' in " + key);
    return t;
  }
  // n tuples of k values of `type`, ASCII or binary; the data ends with the
  // line end that follows binary data.
  void values(std::uint64_t n, std::uint64_t k, const std::string& type, const std::string& what) {
    if (k && n > UINT64_MAX / k / 8) c_.fail("legacy VTK: " + what + " count too large");
    const std::uint64_t total = n * k;
    const std::string desc = what + " (" + std::to_string(n) + " x " + std::to_string(k) + " " + type + ")";
    if (binary_) {
      const int size = vtk_type_size(type);
      const std::uint64_t bytes = size == 0 ? (total + 7) / 8 : total * size;
      c_.need_bytes(bytes, desc);
      c_.skip(bytes);
      return;
    }
    if (total > c_.left() / 2 + 1)
      c_.fail(desc + " cannot fit in the " + std::to_string(c_.left()) + " bytes left (wrong count?)");
    for (std::uint64_t i = 0; i < total; ++i) {
      const std::size_t at = (c_.skip_space(), c_.pos());
      const std::string t = c_.token();
      if (t.empty()) c_.fail_at(at, desc + ": the file ends after " + std::to_string(i) + " values");
      if (!is_number(t)) c_.fail_at(at, desc + ": '" + printable(t) + "' is not a number");
    }
  }
  // Integers of a cell section, ASCII or binary big-endian (4 bytes, or 8 for vtktypeint64 in version 5).
  std::vector<std::int64_t> ints(std::uint64_t n, int size, const std::string& desc) {
    // Checked before the vector below is sized: binary needs `size` bytes per value, ASCII at least 2.
    if (n > c_.left() / (binary_ ? size : 2) + 1)
      c_.too_many(desc + " (" + std::to_string(n) + " integers)", binary_ ? size : 2);
    std::vector<std::int64_t> out;
    out.reserve(n);
    if (binary_) {
      c_.need_bytes(n * size, desc);
      for (std::uint64_t i = 0; i < n; ++i) {
        const std::uint64_t u = read_uint(c_.data().data() + c_.pos(), size, true);
        out.push_back(size == 4 ? static_cast<std::int32_t>(u) : static_cast<std::int64_t>(u));
        c_.skip(size);
      }
      return out;
    }
    for (std::uint64_t i = 0; i < n; ++i) {
      const std::size_t at = (c_.skip_space(), c_.pos());
      const std::string t = c_.token();
      if (t.empty()) c_.fail_at(at, desc + ": the file ends after " + std::to_string(i) + " values");
      if (!is_integer(t)) c_.fail_at(at, desc + ": '" + printable(t) + "' is not an integer");
      out.push_back(std::strtoll(t.c_str(), nullptr, 10));
    }
    return out;
  }
  void check_index(std::int64_t v, const std::string& key) {
    if (v < 0 || static_cast<std::uint64_t>(v) >= counts_.vertices)
      c_.fail(key + ": point index " + std::to_string(v) + " out of range (" + std::to_string(counts_.vertices) +
              " points)");
  }
  void cells(const std::string& key) {
    const std::size_t at = c_.pos();
    const auto a = count_token(key), b = count_token(key);
    c_.rest_of_line();
    if (version5_) {
      // POLYGONS <offsets> <connectivity>, then OFFSETS and CONNECTIVITY arrays.
      auto array = [&](const char* name, std::uint64_t n) {
        const std::size_t kat = (c_.skip_space(), c_.pos());
        if (c_.token() != name) c_.fail_at(kat, key + ": expected " + name);
        const std::string type = type_token(name);
        c_.rest_of_line();
        return ints(n, vtk_type_size(type), key + " " + name);
      };
      const auto offsets = array("OFFSETS", a);
      const auto conn = array("CONNECTIVITY", b);
      if (a == 0) return;
      if (offsets.front() != 0 || static_cast<std::uint64_t>(offsets.back()) != b ||
          !std::is_sorted(offsets.begin(), offsets.end()))
        c_.fail_at(at, key + ": OFFSETS do not run from 0 to the CONNECTIVITY size " + std::to_string(b));
      for (const auto v : conn) check_index(v, key);
      total_cells_ += a - 1;
      if (key == "POLYGONS") counts_.faces += a - 1;
      return;
    }
    // POLYGONS <cells> <size>: size integers, each cell "k i1 .. ik".
    if (a > b) c_.fail_at(at, key + " " + std::to_string(a) + " " + std::to_string(b) + ": more cells than integers");
    const auto v = ints(b, 4, key + " " + std::to_string(a) + " " + std::to_string(b));
    std::uint64_t i = 0;
    for (std::uint64_t cell = 0; cell < a; ++cell) {
      if (i >= v.size())
        c_.fail_at(at, key + ": the declared size " + std::to_string(b) + " ends at cell " + std::to_string(cell) +
                           " of " + std::to_string(a) + " (wrong count)");
      const std::int64_t k = v[i++];
      if (k < 0 || static_cast<std::uint64_t>(k) > v.size() - i)
        c_.fail_at(at, key + ": cell " + std::to_string(cell) + " claims " + std::to_string(k) +
                           " points, past the declared size " + std::to_string(b) + " (wrong count)");
      for (std::int64_t j = 0; j < k; ++j) check_index(v[i++], key);
    }
    if (i != v.size())
      c_.fail_at(at, key + ": " + std::to_string(a) + " cells use " + std::to_string(i) +
                         " integers, the header says " + std::to_string(b) + " (wrong count)");
    total_cells_ += a;
    if (key == "POLYGONS") counts_.faces += a;
  }
  void attribute(std::size_t at, const std::string& key) {
    if (!tuples_ && key != "LOOKUP_TABLE") c_.fail_at(at, "legacy VTK: " + key + " outside POINT_DATA or CELL_DATA");
    c_.token();  // name
    if (key == "SCALARS") {
      const std::string type = type_token(key);
      // An optional component count, then LOOKUP_TABLE on the next line.
      std::string rest = c_.rest_of_line();
      std::uint64_t k = 1;
      if (!rest.empty()) {
        const auto n = parse_count(split(rest)[0]);
        if (!n || *n == 0 || *n > 4)
          c_.fail_at(at, "legacy VTK: SCALARS: bad component count '" + printable(rest) + "'");
        k = *n;
      }
      const std::size_t save = (c_.skip_space(), c_.pos());
      if (c_.token() != "LOOKUP_TABLE") c_.fail_at(save, "legacy VTK: SCALARS without a LOOKUP_TABLE line");
      c_.rest_of_line();
      values(tuples_, k, type, key);
    } else if (key == "COLOR_SCALARS") {
      const auto k = count_token(key);
      c_.rest_of_line();
      values(tuples_, k, binary_ ? "unsigned_char" : "float", key);
    } else if (key == "LOOKUP_TABLE") {
      const auto n = count_token(key);
      c_.rest_of_line();
      values(n, 4, binary_ ? "unsigned_char" : "float", key);
    } else if (key == "TEXTURE_COORDINATES") {
      const auto k = count_token(key);
      const std::string type = type_token(key);
      c_.rest_of_line();
      values(tuples_, k, type, key);
    } else {
      const std::string type = type_token(key);
      c_.rest_of_line();
      values(tuples_, key == "TENSORS" ? 9 : key == "TENSORS6" ? 6 : 3, type, key);
    }
  }
  void field_array() {
    const std::size_t at = (c_.skip_space(), c_.pos());
    const std::string name = c_.token();
    if (name.empty()) c_.fail_at(at, "legacy VTK: FIELD ends early (truncated)");
    const auto k = count_token("FIELD array " + name), n = count_token("FIELD array " + name);
    const std::string type = type_token("FIELD array " + name);
    c_.rest_of_line();
    values(n, k, type, "FIELD array " + printable(name));
  }
  // METADATA: text lines up to an empty line.
  // A METADATA block (COMPONENT_NAMES, INFORMATION ...) is skipped up to the
  // blank line that ends it, so it must be what VTK skips too: text lines
  // that hold no section. Found by fuzzing: 'METADATA eed' followed by binary
  // data and a POLYGONS section this walk skipped, whose cells VTK then read
  // past their end (SEGV in vtkCellArray::AppendLegacyFormat).
  void metadata() {
    const std::size_t at = c_.pos();
    if (const std::string rest = c_.rest_of_line(); !rest.empty())
      c_.fail_at(at, "legacy VTK: METADATA takes nothing on its line, got '" + printable(rest) + "'");
    std::string line;
    while (true) {
      const std::size_t line_at = c_.pos();
      if (!c_.line(line)) return;
      if (line.find_first_not_of(" \t\r") == std::string::npos) return;
      if (line.size() > 255)
        c_.fail_at(line_at,
                   "legacy VTK: a METADATA line of " + std::to_string(line.size()) + " bytes (VTK reads 256 at most)");
      for (const unsigned char ch : line)
        if ((ch < 0x20 || ch > 0x7e) && ch != '\t' && ch != '\r')
          c_.fail_at(line_at, "legacy VTK: METADATA holds a byte that is not text (" + printable(line) +
                                  "); a blank line must end the block");
      const std::string first = line.substr(0, line.find_first_of(" \t\r"));
      for (const char* section : {"POINTS", "VERTICES", "LINES", "POLYGONS", "TRIANGLE_STRIPS", "POINT_DATA",
                                  "CELL_DATA", "DATASET", "FIELD", "SCALARS", "VECTORS", "NORMALS", "METADATA"})
        if (first == section)
          c_.fail_at(line_at, "legacy VTK: the METADATA block runs into section " + first +
                                  " (a blank line must end the block)");
    }
  }

  Cursor& c_;
  bool binary_ = false, version5_ = false;
  ModelFileCounts counts_;
  std::uint64_t total_cells_ = 0, tuples_ = 0;
};

}  // namespace

ModelFileCounts check_model_file(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  Cursor c(path, read_all(path));
  if (c.data().empty()) c.fail_file("empty file (0 bytes)");
  if (ext == ".ply") return check_ply(c);
  if (ext == ".pcd") return check_pcd(c);
  if (ext == ".obj") return check_obj(c);
  if (ext == ".stl") return check_stl(c);
  if (ext == ".vtk") return VtkWalker(c).walk();
  c.fail_file("unsupported format (PLY, PCD, OBJ, STL, VTK)");
}

}  // namespace mspipe::registration
