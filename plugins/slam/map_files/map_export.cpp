#include "map_files/map_export.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "mspipe/artifact.hpp"
#include "mspipe/payloads/surgical_labels.hpp"

namespace mspipe::slam {

namespace {

constexpr const char* kHeaderProperties =
    "property float x\nproperty float y\nproperty float z\n"
    "property float nx\nproperty float ny\nproperty float nz\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\n";
constexpr std::size_t kRecordBytes = 6 * sizeof(float) + 3;

bool little_endian() {
  const std::uint16_t one = 1;
  std::uint8_t first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

void put_float(std::string& out, float v) {
  char b[4];
  std::memcpy(b, &v, 4);
  if (!little_endian()) std::swap(b[0], b[3]), std::swap(b[1], b[2]);
  out.append(b, 4);
}

float get_float(const char* p) {
  char b[4];
  std::memcpy(b, p, 4);
  if (!little_endian()) std::swap(b[0], b[3]), std::swap(b[1], b[2]);
  float v = 0;
  std::memcpy(&v, b, 4);
  return v;
}

}  // namespace

void write_map_ply(const std::string& path, const std::vector<ExportedPoint>& points) {
  std::string body;
  body.reserve(points.size() * kRecordBytes);
  for (const ExportedPoint& p : points) {
    for (int k = 0; k < 3; ++k) put_float(body, static_cast<float>(p.position[k]));
    for (int k = 0; k < 3; ++k) put_float(body, static_cast<float>(p.normal[k]));
    body.push_back(static_cast<char>(p.colour[2]));  // red (colours are BGR)
    body.push_back(static_cast<char>(p.colour[1]));
    body.push_back(static_cast<char>(p.colour[0]));
  }
  try {
    AtomicFile f(path, std::ios::out | std::ios::binary);
    f.stream() << "ply\nformat binary_little_endian 1.0\ncomment mspipe slam.orb map: mean viewing direction as "
                  "normal, colour where first observed\nelement vertex "
               << points.size() << "\n"
               << kHeaderProperties << "end_header\n";
    f.stream().write(body.data(), static_cast<std::streamsize>(body.size()));
    f.commit();
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot write the map " + path + ": " + e.what());
  }
}

std::size_t write_semantic_map_ply(const std::string& path, const std::vector<ExportedPoint>& points) {
  const std::vector<LabelInfo>& table = surgical_labels();
  std::string body;
  std::size_t n = 0;
  for (const ExportedPoint& p : points) {
    if (p.label < 0) continue;
    for (int k = 0; k < 3; ++k) put_float(body, static_cast<float>(p.position[k]));
    for (int k = 0; k < 3; ++k) put_float(body, static_cast<float>(p.normal[k]));
    const auto id = static_cast<std::size_t>(p.label);
    const cv::Vec3b bgr = id < table.size() ? table[id].colour_bgr : cv::Vec3b(128, 128, 128);
    body.push_back(static_cast<char>(bgr[2]));
    body.push_back(static_cast<char>(bgr[1]));
    body.push_back(static_cast<char>(bgr[0]));
    const auto label = static_cast<std::uint16_t>(std::min(p.label, 65535));
    body.push_back(static_cast<char>(label & 0xff));  // little endian
    body.push_back(static_cast<char>(label >> 8));
    ++n;
  }
  try {
    AtomicFile f(path, std::ios::out | std::ios::binary);
    f.stream() << "ply\nformat binary_little_endian 1.0\ncomment mspipe slam.orb semantic map: each point's most "
                  "frequent label, coloured by the thesis's Table 7.1\nelement vertex "
               << n << "\n"
               << kHeaderProperties << "property ushort label\nend_header\n";
    f.stream().write(body.data(), static_cast<std::streamsize>(body.size()));
    f.commit();
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot write the semantic map " + path + ": " + e.what());
  }
  return n;
}

std::vector<ExportedPoint> read_map_ply(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line, header;
  std::size_t count = 0;
  bool have_count = false;
  while (std::getline(in, line)) {
    if (line == "end_header") break;
    header += line + "\n";
    if (line.rfind("element vertex ", 0) == 0) {
      count = std::stoul(line.substr(15));
      have_count = true;
    }
  }
  if (header.rfind("ply\nformat binary_little_endian 1.0\n", 0) != 0 || !have_count ||
      header.find(kHeaderProperties) == std::string::npos)
    throw std::runtime_error(path + ": not a slam.orb map PLY (binary little endian, x y z nx ny nz red green blue)");
  std::string body(count * kRecordBytes, '\0');
  in.read(body.data(), static_cast<std::streamsize>(body.size()));
  if (static_cast<std::size_t>(in.gcount()) != body.size())
    throw std::runtime_error(path + ": truncated: " + std::to_string(count) + " points announced");
  std::vector<ExportedPoint> out(count);
  for (std::size_t i = 0; i < count; ++i) {
    const char* r = body.data() + i * kRecordBytes;
    for (int k = 0; k < 3; ++k) out[i].position[k] = get_float(r + 4 * k);
    for (int k = 0; k < 3; ++k) out[i].normal[k] = get_float(r + 12 + 4 * k);
    out[i].colour =
        cv::Vec3b(static_cast<std::uint8_t>(r[26]), static_cast<std::uint8_t>(r[25]), static_cast<std::uint8_t>(r[24]));
  }
  return out;
}

void write_tracking_csv(const std::string& path, const std::vector<FrameResult>& frames,
                        const std::vector<std::string>& filter_names) {
  AtomicFile f(path);
  f.stream() << "frame,timestamp,state,features,matches,inliers,keyframe,rejected_mask";
  for (const std::string& n : filter_names) f.stream() << ",rejected_" << n;
  f.stream() << ",time_ms,filter_ms\n" << std::setprecision(6) << std::fixed;
  for (const FrameResult& r : frames) {
    f.stream() << r.index << ',' << r.timestamp << ',' << to_string(r.state) << ',' << r.features << ',' << r.matches
               << ',' << r.inliers << ',' << (r.keyframe ? 1 : 0) << ',' << r.rejected_mask;
    for (std::size_t k = 0; k < filter_names.size(); ++k)
      f.stream() << ',' << (k < r.rejected_by_filter.size() ? r.rejected_by_filter[k] : 0);
    f.stream() << ',' << r.time_ms << ',' << r.filter_ms << '\n';
  }
  f.commit();
}

}  // namespace mspipe::slam
