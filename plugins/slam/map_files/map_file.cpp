#include "map_files/map_file.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "mspipe/artifact.hpp"
#include "mspipe/error.hpp"

namespace mspipe::slam {

// Layout (all little-endian; f32/f64 IEEE 754):
//   magic "MSPMAP\r\n" (8 bytes), u32 version, u64 file size
//   u8 mode; camera: i32 width, i32 height, f64 fx fy cx cy, u8 distortion model, u32 n, f64 x n,
//   f64 baseline, f64 th_depth; u32 pyramid levels, f64 factor; u64 vocabulary fingerprint, u64 words
//   u64 next keyframe id, u64 next point id; u32 keyframes, u32 points, u32 origins, u64 origin ids
//   per keyframe: u64 id, u64 frame id, f64 timestamp, pose (f64 qx qy qz qw tx ty tz, T_cw),
//     u8 flags (1 origin, 2 not_erase, 4 kinematics, 8 undistorted keypoints stored, 16 labels stored),
//     [pose of the kinematics, T_world_camera], [version 4 on: u32 map of the Atlas],
//     u64 parent (max: none), u32 loop edges, u64 ids,
//     i32 features rejected by the mask, u32 features, per feature: f32 x y size angle response,
//     i32 octave, [f32 x y undistorted], f32 right_u, f32 depth, u8 rejected, 32 descriptor bytes,
//     [u16 class id per feature (segmentation labels at the features' pixels), version 2 on]
//   per point: u64 id, u64 first keyframe id, u64 first frame id, u64 reference keyframe,
//     f64 x y z, f64 normal x y z, f32 min_distance max_distance, 32 descriptor bytes, u8 b g r,
//     i32 visible, i32 found, u32 observations, (u64 keyframe, u32 feature) each,
//     [version 3 on: u8 has motion, motion (f64 omega, f64 sin x y z, f64 cos x y z)]
//   [version 3 on: u8 has motion field, f64 omega, u32 neighbours, u32 samples,
//     per sample: f64 rest x y z, u8 has motion, motion without omega]
//   u64 FNV-1a 64 of everything before it
// Every motion of a file shares one omega (the model's respiration rate).
namespace {

constexpr char kMagic[8] = {'M', 'S', 'P', 'M', 'A', 'P', '\r', '\n'};
constexpr std::size_t kPreambleBytes = 8 + 4 + 8;
constexpr std::size_t kChecksumBytes = 8;
constexpr int kDescriptorBytes = 32;
constexpr std::uint8_t kFlagOrigin = 1, kFlagNotErase = 2, kFlagKinematics = 4, kFlagUndistorted = 8, kFlagLabels = 16;
// The flags each format version knows (version 1 had no labels; its layout is version 2's without them).
std::uint8_t known_keyframe_flags(std::uint32_t version) {
  return kFlagOrigin | kFlagNotErase | kFlagKinematics | kFlagUndistorted | (version >= 2 ? kFlagLabels : 0);
}

std::uint64_t fnv1a(const std::uint8_t* data, std::size_t n, std::uint64_t h = 0xcbf29ce484222325ull) {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= data[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

class Writer {
 public:
  void u8(std::uint8_t v) { s_.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) {
    u8(static_cast<std::uint8_t>(v));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  void f32(float v) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, 4);
    u32(bits);
  }
  void f64(double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, 8);
    u64(bits);
  }
  void bytes(const void* p, std::size_t n) { s_.append(static_cast<const char*>(p), n); }
  void pose(const Eigen::Isometry3d& T) {
    const Eigen::Quaterniond q(T.linear());
    f64(q.x());
    f64(q.y());
    f64(q.z());
    f64(q.w());
    for (int i = 0; i < 3; ++i) f64(T.translation()[i]);
  }
  std::string& str() { return s_; }

 private:
  std::string s_;
};

class Reader {
 public:
  Reader(const std::string& path, const std::vector<std::uint8_t>& data, std::size_t end)
      : path_(path), data_(data), end_(end) {}
  void context(std::string what) { context_ = std::move(what); }
  std::uint8_t u8() { return *take(1); }
  std::uint16_t u16() {
    const std::uint8_t* p = take(2);
    return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
  }
  std::uint32_t u32() {
    const std::uint8_t* p = take(4);
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t{p[i]} << (8 * i);
    return v;
  }
  std::uint64_t u64() {
    const std::uint8_t* p = take(8);
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t{p[i]} << (8 * i);
    return v;
  }
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  float f32() {
    const std::uint32_t bits = u32();
    float v = 0;
    std::memcpy(&v, &bits, 4);
    return v;
  }
  double f64() {
    const std::uint64_t bits = u64();
    double v = 0;
    std::memcpy(&v, &bits, 8);
    return v;
  }
  const std::uint8_t* bytes(std::size_t n) { return take(n); }
  Eigen::Isometry3d pose() {
    const double x = f64(), y = f64(), z = f64(), w = f64();
    Eigen::Vector3d t;
    for (int i = 0; i < 3; ++i) t[i] = f64();
    const Eigen::Quaterniond q(w, x, y, z);
    if (!std::isfinite(q.norm()) || std::fabs(q.norm() - 1.0) > 1e-6 || !t.allFinite()) fail("invalid pose");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.normalized().toRotationMatrix();
    T.translation() = t;
    return T;
  }
  /// A count that must fit in what is left of the file at `min_bytes_each`.
  std::uint32_t count(std::size_t min_bytes_each, const char* what) { return fits(u32(), min_bytes_each, what); }
  /// `n` items of at least `min_bytes_each` must fit in what is left.
  std::uint32_t fits(std::uint32_t n, std::size_t min_bytes_each, const char* what) {
    if (std::uint64_t{n} * min_bytes_each > end_ - pos_)
      fail(std::string("corrupt map file: ") + std::to_string(n) + " " + what + " cannot fit in the " +
           std::to_string(end_ - pos_) + " bytes left");
    return n;
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw DataError(path_, why + (context_.empty() ? "" : " (" + context_ + ")") + " at byte " + std::to_string(pos_));
  }
  std::size_t position() const { return pos_; }

 private:
  const std::uint8_t* take(std::size_t n) {
    if (n > end_ - pos_) fail("corrupt map file: record runs past the end of the data");
    const std::uint8_t* p = data_.data() + pos_;
    pos_ += n;
    return p;
  }
  const std::string& path_;
  const std::vector<std::uint8_t>& data_;
  std::size_t end_;
  std::size_t pos_ = 0;
  std::string context_;
};

std::uint8_t mode_code(SensorMode m) {
  switch (m) {
    case SensorMode::kMonocular:
      return 0;
    case SensorMode::kStereo:
      return 1;
    case SensorMode::kRgbd:
      return 2;
  }
  return 0;
}

const char* mode_name(SensorMode m) {
  switch (m) {
    case SensorMode::kMonocular:
      return "monocular";
    case SensorMode::kStereo:
      return "stereo";
    case SensorMode::kRgbd:
      return "rgbd";
  }
  return "?";
}

std::string camera_text(const CameraModel& c) {
  std::ostringstream s;
  s.precision(10);
  s << c.width << "x" << c.height << " fx " << c.fx << " fy " << c.fy << " cx " << c.cx << " cy " << c.cy;
  if (c.distortion_model != CameraModel::Distortion::kNone) {
    s << (c.distortion_model == CameraModel::Distortion::kEquidistant ? " equidistant" : " radial-tangential");
    for (double d : c.distortion) s << ' ' << d;
  }
  return s.str();
}

bool close(double a, double b) { return std::fabs(a - b) <= 1e-6 * std::max(1.0, std::fabs(a)); }

bool same_camera(const CameraModel& a, const CameraModel& b) {
  if (a.width != b.width || a.height != b.height || !close(a.fx, b.fx) || !close(a.fy, b.fy) || !close(a.cx, b.cx) ||
      !close(a.cy, b.cy) || a.distortion.size() != b.distortion.size())
    return false;
  const auto nonzero = [](const CameraModel& m) {
    for (double d : m.distortion)
      if (d != 0.0) return true;
    return false;
  };
  if (nonzero(a) || nonzero(b)) {
    if (a.distortion_model != b.distortion_model) return false;
    for (std::size_t i = 0; i < a.distortion.size(); ++i)
      if (!close(a.distortion[i], b.distortion[i])) return false;
  }
  return true;
}

std::vector<std::uint8_t> read_all(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw DataError(path, std::string("cannot open the map file: ") + std::strerror(errno));
  std::vector<std::uint8_t> bytes;
  std::uint8_t chunk[1 << 16];
  std::size_t got = 0;
  while ((got = std::fread(chunk, 1, sizeof(chunk), f)) > 0) bytes.insert(bytes.end(), chunk, chunk + got);
  const bool error = std::ferror(f) != 0;
  std::fclose(f);
  if (error) throw DataError(path, "cannot read the map file");
  return bytes;
}

// Magic, version and size; returns the declared size.
std::uint64_t check_preamble(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    throw DataError(path, "not an mspipe map file (no MSPMAP header)");
  if (bytes.size() < kPreambleBytes)
    throw DataError(path, "truncated map file: " + std::to_string(bytes.size()) + " bytes");
  Reader r(path, bytes, kPreambleBytes);
  r.bytes(sizeof(kMagic));
  const std::uint32_t version = r.u32();
  const std::uint64_t size = r.u64();
  if (version < kOldestMapFileVersion || version > kMapFileVersion)
    throw DataError(path, "map file format version " + std::to_string(version) + ", this build reads versions " +
                              std::to_string(kOldestMapFileVersion) + "-" + std::to_string(kMapFileVersion));
  if (bytes.size() < size)
    throw DataError(path, "truncated map file: " + std::to_string(bytes.size()) + " bytes, its header says " +
                              std::to_string(size));
  if (bytes.size() > size)
    throw DataError(path, "map file has " + std::to_string(bytes.size() - size) + " unexpected trailing bytes");
  if (size < kPreambleBytes + kChecksumBytes) throw DataError(path, "truncated map file: no content");
  return size;
}

MapFileHeader read_header(Reader& r, std::uint64_t size, std::uint64_t* next_kf, std::uint64_t* next_point) {
  MapFileHeader h;
  h.bytes = size;
  r.context("header");
  r.bytes(sizeof(kMagic));
  h.version = r.u32();
  r.u64();
  const std::uint8_t mode = r.u8();
  if (mode > 2) r.fail("unknown sensor mode " + std::to_string(mode));
  h.mode = mode == 0 ? SensorMode::kMonocular : mode == 1 ? SensorMode::kStereo : SensorMode::kRgbd;
  CameraModel& c = h.camera;
  c.width = r.i32();
  c.height = r.i32();
  c.fx = r.f64();
  c.fy = r.f64();
  c.cx = r.f64();
  c.cy = r.f64();
  const std::uint8_t model = r.u8();
  if (model > 2) r.fail("unknown distortion model " + std::to_string(model));
  c.distortion_model = static_cast<CameraModel::Distortion>(model);
  const std::uint32_t n = r.count(8, "distortion coefficients");
  // As many coefficients as the model takes (make_slam_camera's rule; it threw
  // std::invalid_argument for a header with 0, found by fuzzing).
  if ((c.distortion_model == CameraModel::Distortion::kEquidistant && n != 4) ||
      (c.distortion_model == CameraModel::Distortion::kRadialTangential && n != 4 && n != 5 && n != 8))
    r.fail(std::string("corrupt map file: ") +
           (c.distortion_model == CameraModel::Distortion::kEquidistant
                ? "equidistant distortion needs 4"
                : "radial-tangential distortion needs 4, 5 or 8") +
           " coefficients, the header has " + std::to_string(n));
  for (std::uint32_t i = 0; i < n; ++i) c.distortion.push_back(r.f64());
  h.baseline_m = r.f64();
  h.th_depth_m = r.f64();
  h.pyramid_levels = static_cast<int>(r.u32());
  h.pyramid_factor = r.f64();
  if (!c.valid() || !(h.baseline_m >= 0) || !(h.pyramid_levels >= 1 && h.pyramid_levels <= 64) ||
      !(h.pyramid_factor > 1))
    r.fail("invalid camera or pyramid in the header");
  h.vocabulary_fingerprint = r.u64();
  h.vocabulary_words = r.u64();
  const std::uint64_t nk = r.u64(), np = r.u64();
  if (next_kf) *next_kf = nk;
  if (next_point) *next_point = np;
  h.keyframes = r.u32();
  h.points = r.u32();
  return h;
}

void check_expectations(const std::string& path, const MapFileHeader& h, const MapLoadExpectations& e,
                        const BowVocabulary& vocabulary) {
  const std::uint64_t fingerprint = vocabulary_fingerprint(vocabulary);
  if (fingerprint != h.vocabulary_fingerprint || vocabulary.size() != h.vocabulary_words) {
    std::ostringstream why;
    why << "the map was saved with another vocabulary (" << h.vocabulary_words << " words, fingerprint " << std::hex
        << h.vocabulary_fingerprint << std::dec << "); this run's has " << vocabulary.size() << " words, fingerprint "
        << std::hex << fingerprint;
    throw DataError(path, why.str());
  }
  if (e.mode && *e.mode != h.mode)
    throw DataError(
        path, std::string("the map was saved in ") + mode_name(h.mode) + " mode; this run is " + mode_name(*e.mode));
  if (e.camera && !same_camera(*e.camera, h.camera))
    throw DataError(path, "the map was saved with camera " + camera_text(h.camera) + "; this run's camera is " +
                              camera_text(*e.camera));
  if (e.baseline_m && !close(*e.baseline_m, h.baseline_m))
    throw DataError(path, "the map was saved with a baseline of " + std::to_string(h.baseline_m) +
                              " m; this run's is " + std::to_string(*e.baseline_m) + " m");
  if ((e.pyramid_levels && *e.pyramid_levels != h.pyramid_levels) ||
      (e.pyramid_factor && !close(*e.pyramid_factor, h.pyramid_factor)))
    throw DataError(path, "the map was saved with a " + std::to_string(h.pyramid_levels) + "-level pyramid of factor " +
                              std::to_string(h.pyramid_factor) + "; this run extracts " +
                              std::to_string(e.pyramid_levels.value_or(h.pyramid_levels)) + " levels of factor " +
                              std::to_string(e.pyramid_factor.value_or(h.pyramid_factor)));
}

void write_motion_parts(Writer& w, const PointMotion& m) {
  for (int i = 0; i < 3; ++i) w.f64(m.sin_part[i]);
  for (int i = 0; i < 3; ++i) w.f64(m.cos_part[i]);
}

PointMotionPtr read_motion(Reader& r, double omega) {
  PointMotion m;
  m.omega = omega;
  for (int i = 0; i < 3; ++i) m.sin_part[i] = r.f64();
  for (int i = 0; i < 3; ++i) m.cos_part[i] = r.f64();
  if (!m.sin_part.allFinite() || !m.cos_part.allFinite()) r.fail("non-finite breathing motion");
  return std::make_shared<const PointMotion>(m);
}

double read_omega(Reader& r) {
  const double omega = r.f64();
  if (!std::isfinite(omega) || omega <= 0.0)
    r.fail("breathing motion of angular frequency " + std::to_string(omega) + " rad/s (must be finite and > 0)");
  return omega;
}

}  // namespace

std::uint64_t vocabulary_fingerprint(const BowVocabulary& vocabulary) {
  Writer w;
  w.u32(static_cast<std::uint32_t>(vocabulary.branching()));
  w.u32(static_cast<std::uint32_t>(vocabulary.depth()));
  w.u64(vocabulary.size());
  w.u64(vocabulary.num_nodes());
  w.u32(vocabulary.training_images());
  w.u64(vocabulary.training_descriptors());
  for (std::uint32_t word = 0; word < vocabulary.size(); ++word) w.f32(static_cast<float>(vocabulary.idf(word)));
  return fnv1a(reinterpret_cast<const std::uint8_t*>(w.str().data()), w.str().size());
}

MapFileHeader save_map(const std::string& path, const Map& map, SensorMode mode, const BowVocabulary& vocabulary,
                       std::uint32_t version) {
  if (version < kOldestMapFileVersion || version > kMapFileVersion)
    throw std::invalid_argument("save_map " + path + ": format version " + std::to_string(version) +
                                " is not one this build writes (" + std::to_string(kOldestMapFileVersion) + "-" +
                                std::to_string(kMapFileVersion) + ")");
  Writer w;
  MapFileHeader h;
  {
    std::lock_guard<std::mutex> lock(map.mutex());
    const std::vector<KeyFramePtr> keyframes = map.keyframes();
    const std::vector<MapPointPtr> points = map.points();
    if (keyframes.empty()) throw std::invalid_argument("save_map " + path + ": the map has no keyframes");
    const SlamCamera& cam = *keyframes.front()->camera;
    const ScalePyramid& pyr = *keyframes.front()->pyramid;
    for (const KeyFramePtr& k : keyframes)
      if (!same_camera(k->camera->model, cam.model) || !close(k->camera->baseline, cam.baseline))
        throw std::invalid_argument("save_map " + path + ": keyframe " + std::to_string(k->id) +
                                    " has another camera than keyframe " + std::to_string(keyframes.front()->id));

    w.bytes(kMagic, sizeof(kMagic));
    w.u32(version);
    w.u64(0);  // file size, set below
    w.u8(mode_code(mode));
    w.i32(cam.model.width);
    w.i32(cam.model.height);
    w.f64(cam.model.fx);
    w.f64(cam.model.fy);
    w.f64(cam.model.cx);
    w.f64(cam.model.cy);
    w.u8(static_cast<std::uint8_t>(cam.model.distortion_model));
    w.u32(static_cast<std::uint32_t>(cam.model.distortion.size()));
    for (double d : cam.model.distortion) w.f64(d);
    w.f64(cam.baseline);
    w.f64(cam.th_depth);
    w.u32(static_cast<std::uint32_t>(pyr.levels));
    w.f64(pyr.factor);
    w.u64(vocabulary_fingerprint(vocabulary));
    w.u64(vocabulary.size());
    std::uint64_t next_kf = 0, next_point = 0;
    for (const KeyFramePtr& k : keyframes) next_kf = std::max(next_kf, k->id + 1);
    for (const MapPointPtr& p : points) next_point = std::max(next_point, p->id + 1);
    w.u64(next_kf);
    w.u64(next_point);
    w.u32(static_cast<std::uint32_t>(keyframes.size()));
    w.u32(static_cast<std::uint32_t>(points.size()));
    std::vector<std::uint64_t> origins;
    for (const KeyFramePtr& o : map.origins)
      if (o && !o->bad() && map.keyframe(o->id) == o) origins.push_back(o->id);
    w.u32(static_cast<std::uint32_t>(origins.size()));
    for (std::uint64_t id : origins) w.u64(id);

    const auto live = [&map](const KeyFramePtr& k) { return k && !k->bad() && map.keyframe(k->id) == k; };
    if (version < 4 && map.map_ids().size() > 1)
      throw std::invalid_argument("save_map " + path + ": the map holds " + std::to_string(map.map_ids().size()) +
                                  " maps (the Atlas), which format version " + std::to_string(version) +
                                  " cannot hold (version 4 on)");
    for (const KeyFramePtr& k : keyframes) {
      const FeatureSet& f = k->features;
      bool undistorted = false;
      for (std::size_t i = 0; i < f.size() && !undistorted; ++i) undistorted = f.keys[i].pt != f.keys_un[i].pt;
      const bool labelled = !f.labels.empty();
      if (labelled && f.labels.size() != f.size())
        throw std::invalid_argument("save_map " + path + ": keyframe " + std::to_string(k->id) + " has " +
                                    std::to_string(f.labels.size()) + " labels for " + std::to_string(f.size()) +
                                    " features");
      if (labelled && version < 2)
        throw std::invalid_argument("save_map " + path + ": keyframe " + std::to_string(k->id) +
                                    " has class labels, which format version " + std::to_string(version) +
                                    " cannot hold (version 2 on)");
      w.u64(k->id);
      w.u64(k->frame_id);
      w.f64(k->timestamp);
      w.pose(k->T_cw());
      w.u8(static_cast<std::uint8_t>((k->origin ? kFlagOrigin : 0) | (k->not_erase ? kFlagNotErase : 0) |
                                     (k->has_kinematics ? kFlagKinematics : 0) | (undistorted ? kFlagUndistorted : 0) |
                                     (labelled ? kFlagLabels : 0)));
      if (k->has_kinematics) w.pose(k->kinematic_T_world_camera);
      if (version >= 4) w.u32(k->map_id);
      w.u64(live(k->parent()) ? k->parent()->id : kNoId);
      std::vector<std::uint64_t> loops;
      for (const auto& [id, l] : k->loop_edges)
        if (live(l)) loops.push_back(id);
      w.u32(static_cast<std::uint32_t>(loops.size()));
      for (std::uint64_t id : loops) w.u64(id);
      w.i32(f.rejected_by_mask);
      w.u32(static_cast<std::uint32_t>(f.size()));
      for (std::size_t i = 0; i < f.size(); ++i) {
        const cv::KeyPoint& kp = f.keys[i];
        w.f32(kp.pt.x);
        w.f32(kp.pt.y);
        w.f32(kp.size);
        w.f32(kp.angle);
        w.f32(kp.response);
        w.i32(kp.octave);
        if (undistorted) {
          w.f32(f.keys_un[i].pt.x);
          w.f32(f.keys_un[i].pt.y);
        }
        w.f32(f.right_u[i]);
        w.f32(f.depth[i]);
        w.u8(f.rejected.empty() ? 0 : f.rejected[i]);
        w.bytes(f.descriptors.ptr<std::uint8_t>(static_cast<int>(i)), kDescriptorBytes);
      }
      if (labelled)
        for (std::uint16_t label : f.labels) w.u16(label);
    }
    for (const MapPointPtr& p : points) {
      w.u64(p->id);
      w.u64(p->first_keyframe_id);
      w.u64(p->first_frame_id);
      w.u64(p->reference ? p->reference->id : kNoId);
      for (int i = 0; i < 3; ++i) w.f64(p->position[i]);
      for (int i = 0; i < 3; ++i) w.f64(p->normal[i]);
      w.f32(p->min_distance);
      w.f32(p->max_distance);
      if (p->descriptor.rows == 1 && p->descriptor.cols == kDescriptorBytes && p->descriptor.type() == CV_8U) {
        w.bytes(p->descriptor.ptr<std::uint8_t>(0), kDescriptorBytes);
      } else {
        throw std::invalid_argument("save_map " + path + ": map point " + std::to_string(p->id) + " has no descriptor");
      }
      w.u8(p->colour[0]);
      w.u8(p->colour[1]);
      w.u8(p->colour[2]);
      w.i32(p->visible);
      w.i32(p->found);
      std::vector<std::pair<std::uint64_t, int>> obs;
      for (const auto& [kf_id, o] : p->observations())
        if (live(o.keyframe)) obs.emplace_back(kf_id, o.index);
      w.u32(static_cast<std::uint32_t>(obs.size()));
      for (const auto& [kf_id, index] : obs) {
        w.u64(kf_id);
        w.u32(static_cast<std::uint32_t>(index));
      }
      if (version < 3) {
        if (p->motion)
          throw std::invalid_argument("save_map " + path + ": map point " + std::to_string(p->id) +
                                      " has a breathing motion, which format version " + std::to_string(version) +
                                      " cannot hold (version 3 on)");
        continue;
      }
      w.u8(p->motion ? 1 : 0);
      if (p->motion) {
        w.f64(p->motion->omega);
        write_motion_parts(w, *p->motion);
      }
    }
    const MotionFieldPtr& field = map.motion_field();
    if (field && version < 3)
      throw std::invalid_argument("save_map " + path + ": the map has a breathing motion field, which format version " +
                                  std::to_string(version) + " cannot hold (version 3 on)");
    if (version >= 3) w.u8(field ? 1 : 0);
    if (field) {
      w.f64(field->omega());
      w.u32(static_cast<std::uint32_t>(field->neighbours()));
      w.u32(static_cast<std::uint32_t>(field->samples().size()));
      for (const MotionField::Sample& sample : field->samples()) {
        for (int i = 0; i < 3; ++i) w.f64(sample.rest[i]);
        w.u8(sample.motion ? 1 : 0);
        if (sample.motion) write_motion_parts(w, *sample.motion);
      }
    }
    h.mode = mode;
    h.camera = cam.model;
    h.baseline_m = cam.baseline;
    h.th_depth_m = cam.th_depth;
    h.pyramid_levels = pyr.levels;
    h.pyramid_factor = pyr.factor;
    h.keyframes = keyframes.size();
    h.points = points.size();
  }
  std::string& s = w.str();
  const std::uint64_t size = s.size() + kChecksumBytes;
  for (int i = 0; i < 8; ++i) s[12 + static_cast<std::size_t>(i)] = static_cast<char>(size >> (8 * i));
  w.u64(fnv1a(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
  write_file_atomically(path, s);
  h.version = version;
  h.vocabulary_fingerprint = vocabulary_fingerprint(vocabulary);
  h.vocabulary_words = vocabulary.size();
  h.bytes = size;
  return h;
}

MapFileHeader read_map_header(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_all(path);
  const std::uint64_t size = check_preamble(path, bytes);
  Reader r(path, bytes, size - kChecksumBytes);
  return read_header(r, size, nullptr, nullptr);
}

LoadedMap load_map(const std::string& path, Map& map, const BowVocabulary& vocabulary,
                   const MapLoadExpectations& expect) {
  const auto t0 = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(map.mutex());
    if (map.num_keyframes() > 0 || map.num_points() > 0)
      throw std::invalid_argument("load_map " + path + ": the map to load into is not empty");
  }
  const std::vector<std::uint8_t> bytes = read_all(path);
  const std::uint64_t size = check_preamble(path, bytes);
  std::uint64_t stored = 0;
  for (std::size_t i = 0; i < kChecksumBytes; ++i) stored |= std::uint64_t{bytes[size - kChecksumBytes + i]} << (8 * i);
  if (fnv1a(bytes.data(), size - kChecksumBytes) != stored)
    throw DataError(path, "corrupt map file: checksum mismatch");
  Reader r(path, bytes, size - kChecksumBytes);
  std::uint64_t next_kf = 0, next_point = 0;
  LoadedMap out;
  out.header = read_header(r, size, &next_kf, &next_point);
  const MapFileHeader& h = out.header;
  check_expectations(path, h, expect, vocabulary);

  SlamCamera camera;
  try {
    camera = make_slam_camera(h.camera, h.baseline_m, 1.0);
  } catch (const std::invalid_argument& e) {  // a rule of make_slam_camera the header check does not repeat
    throw DataError(path, std::string("corrupt map file: the header's camera: ") + e.what());
  }
  camera.th_depth = h.th_depth_m;
  out.camera = std::make_shared<const SlamCamera>(camera);
  out.pyramid = std::make_shared<const ScalePyramid>(ScalePyramid::make(h.pyramid_levels, h.pyramid_factor));
  const auto levels = static_cast<std::int32_t>(h.pyramid_levels);

  const std::uint32_t num_origins = r.count(8, "origins");
  std::vector<std::uint64_t> origin_ids;
  for (std::uint32_t i = 0; i < num_origins; ++i) origin_ids.push_back(r.u64());

  // Everything is built aside and handed to the map at the end, so an error
  // leaves the map empty.
  std::map<std::uint64_t, KeyFramePtr> keyframes;
  std::map<std::uint64_t, std::uint32_t> map_ids;
  std::map<std::uint64_t, std::uint64_t> parents;
  std::map<std::uint64_t, std::vector<std::uint64_t>> loops;
  for (std::uint64_t k = 0; k < h.keyframes; ++k) {
    r.context("keyframe " + std::to_string(k) + " of " + std::to_string(h.keyframes));
    const std::uint64_t id = r.u64(), frame_id = r.u64();
    const double timestamp = r.f64();
    const Eigen::Isometry3d T_cw = r.pose();
    const std::uint8_t flags = r.u8();
    if ((flags & ~known_keyframe_flags(h.version)) != 0)
      r.fail("unknown flags " + std::to_string(flags) + " for format version " + std::to_string(h.version));
    Eigen::Isometry3d kinematics = Eigen::Isometry3d::Identity();
    if (flags & kFlagKinematics) kinematics = r.pose();
    map_ids[id] = h.version >= 4 ? r.u32() : 0;
    parents[id] = r.u64();
    const std::uint32_t num_loops = r.count(8, "loop edges");
    for (std::uint32_t i = 0; i < num_loops; ++i) loops[id].push_back(r.u64());
    FeatureSet f;
    f.rejected_by_mask = r.i32();
    const bool undistorted = (flags & kFlagUndistorted) != 0;
    const std::uint32_t n = r.count(24 + 9 + kDescriptorBytes, "features");
    f.keys.resize(n);
    f.right_u.resize(n);
    f.depth.resize(n);
    f.rejected.resize(n);
    f.descriptors.create(static_cast<int>(n), kDescriptorBytes, CV_8U);
    std::vector<cv::Point2f> un(undistorted ? n : 0);
    for (std::uint32_t i = 0; i < n; ++i) {
      cv::KeyPoint& kp = f.keys[i];
      kp.pt.x = r.f32();
      kp.pt.y = r.f32();
      kp.size = r.f32();
      kp.angle = r.f32();
      kp.response = r.f32();
      kp.octave = r.i32();
      if (kp.octave < 0 || kp.octave >= levels)
        r.fail("feature " + std::to_string(i) + " at pyramid level " + std::to_string(kp.octave));
      if (undistorted) {
        un[i].x = r.f32();
        un[i].y = r.f32();
      }
      f.right_u[i] = r.f32();
      f.depth[i] = r.f32();
      f.rejected[i] = r.u8();
      std::memcpy(f.descriptors.ptr<std::uint8_t>(static_cast<int>(i)), r.bytes(kDescriptorBytes), kDescriptorBytes);
    }
    if (flags & kFlagLabels) {
      f.labels.resize(n);
      for (std::uint32_t i = 0; i < n; ++i) f.labels[i] = r.u16();
    }
    f.keys_un = f.keys;
    for (std::uint32_t i = 0; i < un.size(); ++i) f.keys_un[i].pt = un[i];
    f.grid.build(f.keys_un, *out.camera);
    f.compute_bow(vocabulary);
    auto kf = std::make_shared<KeyFrame>(id, frame_id, timestamp, out.camera, out.pyramid, std::move(f), T_cw);
    kf->origin = (flags & kFlagOrigin) != 0;
    kf->not_erase = (flags & kFlagNotErase) != 0;
    kf->has_kinematics = (flags & kFlagKinematics) != 0;
    kf->kinematic_T_world_camera = kinematics;
    if (!keyframes.emplace(id, kf).second) r.fail("duplicate keyframe id " + std::to_string(id));
  }
  const auto keyframe = [&](std::uint64_t id) -> KeyFramePtr {
    const auto it = keyframes.find(id);
    return it == keyframes.end() ? nullptr : it->second;
  };

  struct PendingPoint {
    MapPointPtr point;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> observations;
  };
  std::vector<PendingPoint> points;
  // The header's count, before anything is reserved for it (a few bytes claiming 4e9 points; found by fuzzing):
  // ids, position, normal, distances, descriptor, colour, counters.
  r.context("map points");
  points.reserve(
      r.fits(static_cast<std::uint32_t>(h.points), 4 * 8 + 6 * 8 + 2 * 4 + kDescriptorBytes + 3 + 3 * 4, "map points"));
  std::set<std::pair<std::uint64_t, std::uint32_t>> observed;  // (keyframe, feature): one point each
  std::set<std::uint64_t> point_ids;
  for (std::uint64_t k = 0; k < h.points; ++k) {
    r.context("map point " + std::to_string(k) + " of " + std::to_string(h.points));
    const std::uint64_t id = r.u64(), first_kf = r.u64(), first_frame = r.u64(), reference = r.u64();
    Eigen::Vector3d position, normal;
    for (int i = 0; i < 3; ++i) position[i] = r.f64();
    for (int i = 0; i < 3; ++i) normal[i] = r.f64();
    if (!position.allFinite() || !normal.allFinite()) r.fail("non-finite position");
    // The first keyframe may have been culled: the reference stands in for it.
    const KeyFramePtr first = keyframe(first_kf) ? keyframe(first_kf) : keyframe(reference);
    auto p = std::make_shared<MapPoint>(id, position, first, first_frame);
    p->reference = keyframe(reference);
    p->normal = normal;
    p->min_distance = r.f32();
    p->max_distance = r.f32();
    p->descriptor = cv::Mat(1, kDescriptorBytes, CV_8U);
    std::memcpy(p->descriptor.ptr<std::uint8_t>(0), r.bytes(kDescriptorBytes), kDescriptorBytes);
    p->colour[0] = r.u8();
    p->colour[1] = r.u8();
    p->colour[2] = r.u8();
    p->visible = r.i32();
    p->found = r.i32();
    if (!point_ids.insert(id).second) r.fail("duplicate map point id " + std::to_string(id));
    PendingPoint pending{p, {}};
    const std::uint32_t num_obs = r.count(12, "observations");
    for (std::uint32_t i = 0; i < num_obs; ++i) {
      const std::uint64_t kf_id = r.u64();
      const std::uint32_t index = r.u32();
      const KeyFramePtr kf = keyframe(kf_id);
      if (!kf) r.fail("observation by unknown keyframe " + std::to_string(kf_id));
      if (index >= kf->features.size())
        r.fail("observation of feature " + std::to_string(index) + " of keyframe " + std::to_string(kf_id) +
               ", which has " + std::to_string(kf->features.size()));
      if (!observed.insert({kf_id, index}).second)
        r.fail("feature " + std::to_string(index) + " of keyframe " + std::to_string(kf_id) + " observes two points");
      pending.observations.emplace_back(kf_id, index);
    }
    if (h.version >= 3 && r.u8() != 0) {
      p->motion = read_motion(r, read_omega(r));
      ++out.breathing_points;
    }
    if (!p->reference) {
      if (pending.observations.empty()) r.fail("point without reference keyframe or observations");
      p->reference = keyframe(pending.observations.front().first);
    }
    points.push_back(std::move(pending));
  }
  MotionFieldPtr field;
  r.context("the motion field");
  if (h.version >= 3 && r.u8() != 0) {
    const double omega = read_omega(r);
    const std::uint32_t neighbours = r.u32();
    if (neighbours < 1) r.fail("motion field of " + std::to_string(neighbours) + " neighbours (must be >= 1)");
    const std::uint32_t n = r.count(3 * 8 + 1, "motion field samples");
    std::vector<MotionField::Sample> samples(n);
    for (MotionField::Sample& sample : samples) {
      for (int i = 0; i < 3; ++i) sample.rest[i] = r.f64();
      if (!sample.rest.allFinite()) r.fail("non-finite motion field sample");
      if (r.u8() != 0) sample.motion = read_motion(r, omega);
    }
    field = std::make_shared<const MotionField>(omega, std::move(samples), static_cast<int>(neighbours));
  }
  r.context("");
  if (r.position() != size - kChecksumBytes) r.fail("corrupt map file: unread bytes before the checksum");
  for (const auto& [id, parent] : parents)
    if (parent != kNoId && !keyframe(parent))
      throw DataError(
          path, "corrupt map file: keyframe " + std::to_string(id) + " has unknown parent " + std::to_string(parent));
  for (const auto& [id, ids] : loops)
    for (std::uint64_t l : ids)
      if (!keyframe(l))
        throw DataError(path, "corrupt map file: keyframe " + std::to_string(id) + " has a loop edge to unknown " +
                                  std::to_string(l));
  for (std::uint64_t o : origin_ids)
    if (!keyframe(o)) throw DataError(path, "corrupt map file: unknown origin keyframe " + std::to_string(o));

  // A point belongs to one map of the Atlas: keyframes of two never share one.
  for (const PendingPoint& pp : points) {
    std::set<std::uint32_t> maps;
    for (const auto& [kf_id, index] : pp.observations) maps.insert(map_ids.at(kf_id));
    if (maps.size() > 1)
      throw DataError(path, "corrupt map file: point " + std::to_string(pp.point->id) +
                                " is observed by keyframes of " + std::to_string(maps.size()) + " different maps");
  }

  std::lock_guard<std::mutex> lock(map.mutex());
  for (const auto& [id, kf] : keyframes) {
    kf->map_id = map_ids.at(id);
    map.add_keyframe(kf);
  }
  if (field) map.set_motion(std::move(field), {}, {});
  for (PendingPoint& pp : points) {
    map.add_point(pp.point);
    for (const auto& [kf_id, index] : pp.observations)
      map.add_observation(pp.point, keyframes.at(kf_id), static_cast<int>(index));
  }
  // The covisibility graph from the observations; the spanning tree as saved
  // (update_connections links a first parent that the saved one replaces).
  for (const auto& [id, kf] : keyframes) kf->update_connections();
  for (const auto& [id, kf] : keyframes) {
    const KeyFramePtr parent = keyframe(parents[id]);
    if (kf->parent() == parent) continue;
    if (kf->parent()) kf->parent()->erase_child(id);
    kf->set_parent(parent);
  }
  for (const auto& [id, ids] : loops)
    for (std::uint64_t l : ids) keyframes[id]->loop_edges[l] = keyframes[l];
  for (std::uint64_t o : origin_ids) map.origins.push_back(keyframes[o]);
  for (const auto& [id, kf] : keyframes) map.database().add(id, kf->features.bow);
  map.reserve_ids(next_kf, next_point);
  if (!keyframes.empty()) map.set_active_map(keyframes.rbegin()->second->map_id);  // the newest keyframe's
  out.load_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace mspipe::slam
