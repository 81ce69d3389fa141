#include "synthetic_endoscope.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "mspipe/payloads/surgical_labels.hpp"

namespace mspipe::synthetic {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// An independent random stream per (seed, frame, purpose): frames can be rendered in any order.
// The ground truth of one pixel of triangle (a, b, c) at barycentric (w0, w1, w2):
// a tissue pixel takes its nearest vertex's label; the mask is the instruments'
// (the catheter is not one). `label` and `mask` may be null.
void write_pixel_truth(std::uint8_t material, std::size_t a, std::size_t b, std::size_t c, float w0, float w1, float w2,
                       const std::vector<std::uint16_t>& tissue_labels, int catheter_label, int instrument_label,
                       std::uint8_t* label, std::uint8_t* mask) {
  if (label) {
    if (material == Geometry::kTissue) {
      const std::size_t nearest = (w0 >= w1 && w0 >= w2) ? a : (w1 >= w2 ? b : c);
      *label = static_cast<std::uint8_t>(tissue_labels[nearest]);
    } else {
      *label = static_cast<std::uint8_t>(material == Geometry::kCatheter ? catheter_label : instrument_label);
    }
  }
  if (mask) *mask = material == Geometry::kShaft || material == Geometry::kJaw ? 255 : 0;
}

std::mt19937_64 stream_rng(std::uint64_t seed, std::uint64_t frame, std::uint64_t purpose) {
  return std::mt19937_64(splitmix64(splitmix64(splitmix64(seed) ^ frame) ^ (purpose * 0x632BE59BD9B4E019ull)));
}

enum Purpose : std::uint64_t {
  kKinematics = 1,
  kPhase = 2,
  kTof = 3,
  kPoints = 4,
  kImageNoise = 5,
  kRightNoise = 6,
  kDepthNoise = 7,
  kTofRealistic = 8
};

SceneOptions scene_options(const SyntheticEndoscopeOptions& o) {
  SceneOptions s;
  s.breathing = o.breathing;
  return s;
}

TextureOptions texture_options(const SyntheticEndoscopeOptions& o) {
  TextureOptions t;
  t.detailed = o.texture;
  t.seed = o.seed;
  return t;
}

/// Albedo (BGR) and specular strength of the instrument materials.
const Eigen::Vector3f kShaftColour(38, 38, 42), kJawColour(165, 168, 172);

SyntheticEndoscopeOptions effective(SyntheticEndoscopeOptions o) {
  if (o.realism == Realism::kIdeal) o.switch_off_realism();
  if (const std::string e = o.interruption.validate(); o.interruption.kind != InterruptionKind::kNone && !e.empty())
    throw std::invalid_argument("SyntheticEndoscopeOptions: " + e);
  if (o.interruption.kind == InterruptionKind::kWithdrawal) {  // a camera motion: the arm pulls the shaft back
    o.motion.withdrawal_start_s = o.interruption.start_s;
    o.motion.withdrawal_end_s = o.interruption.end_s;
    o.motion.withdrawal_m = o.interruption.withdrawal_m;
  }
  if (o.interruption.kind == InterruptionKind::kElsewhere) {  // the arm re-aims the shaft while the lens is blind
    o.motion.reaim_start_s = o.interruption.start_s;
    o.motion.reaim_end_s = o.interruption.end_s;
    o.motion.reaim_hold_s = o.interruption.reaim_hold_s;
    o.motion.reaim_back_s = o.interruption.reaim_back_s;
    o.motion.reaim_deg = o.interruption.reaim_deg;
  }
  return o;
}

bool any_camera_effect(const CameraEffectsOptions& c) {
  return c.noise || c.motion_blur || c.vignetting || c.distortion || c.auto_exposure;
}

/// The tissue texture: real frames when asked for and found, else the procedural one; `source` says which and why.
TissueTexture make_texture(const Scene& scene, const SyntheticEndoscopeOptions& o, std::string& source, bool& real) {
  const TextureOptions t = texture_options(o);
  real = false;
  source = "procedural";
  if (!o.real_texture.enabled) return TissueTexture(scene, t);
  const TextureImages images = find_texture_images(o.real_texture, o.seed);
  if (!images.images.empty()) {
    const cv::Mat atlas = real_tissue_atlas(images, TissueTexture::size_for(scene, t), o.real_texture.patch_px, o.seed);
    if (!atlas.empty()) {
      real = true;
      source =
          "real: " + std::to_string(images.images.size()) + " frames from " + images.origin +
          (images.refused_split > 0 ? " (" + std::to_string(images.refused_split) + " not in the train split left out)"
                                    : std::string());
      return TissueTexture(scene, t, atlas, o.real_texture.organ_tint);
    }
  }
  source = "procedural (no real tissue texture: " +
           (images.problem.empty() ? std::string("no frame could be read from ") + images.origin : images.problem) +
           ")";
  return TissueTexture(scene, t);
}

/// Where the endoscope's mean optical axis meets the tissue (world x, y): the realistic tools work there.
Eigen::Vector2d view_centre(const Scene& scene, const RcmMotionOptions& motion) {
  const Eigen::Isometry3d T = RcmMotion(motion).pose(0.0);
  const Eigen::Vector3d o = T.translation(), d = T.linear().col(2);
  for (double s = 0.0; s < 0.5; s += 0.0005) {
    const Eigen::Vector3d p = o + s * d;
    if (p.z() <= scene.height(p.x(), p.y())) return p.head<2>();
  }
  return o.head<2>();
}

Instruments make_instruments(const Scene& scene, const SyntheticEndoscopeOptions& o) {
  if (!o.realistic_tools.enabled)
    return Instruments(o.instruments, o.seed, scene, o.instrument_clearance_m, o.instrument_spread);
  return Instruments(o.instruments, o.seed, scene, o.instrument_clearance_m, o.instrument_spread, o.realistic_tools,
                     view_centre(scene, o.motion));
}

}  // namespace

void SyntheticEndoscopeOptions::switch_off_realism() {
  real_texture.enabled = false;
  shading.enabled = false;
  camera_effects.noise = camera_effects.motion_blur = camera_effects.vignetting = false;
  camera_effects.distortion = camera_effects.auto_exposure = false;
  depth_noise.enabled = false;
  kinematic_bias.enabled = false;
  realistic_tools.enabled = false;
}

struct SyntheticEndoscope::World {
  std::vector<Eigen::Vector3f> vertices;  ///< deformed tissue, then instruments (world)
  std::vector<Eigen::Vector3f> normals;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<std::uint8_t> material;
  std::size_t tissue_vertices = 0;
  std::size_t catheter_first = 0;            ///< first vertex of the catheter's tube
  std::vector<Eigen::Vector2f> catheter_uv;  ///< (s, angle) of each tube vertex
  std::vector<Eigen::Vector2f> tool_uv;      ///< realistic instruments: per vertex from tissue_vertices on
  std::vector<std::uint8_t> tool_part;
};

SyntheticEndoscope::SyntheticEndoscope(const SyntheticEndoscopeOptions& options)
    : options_(effective(options)),
      scene_(scene_options(options_)),
      texture_(make_texture(scene_, options_, texture_source_, real_texture_)),
      motion_(options_.motion),
      instruments_(make_instruments(scene_, options_)) {
  camera_.width = options_.width;
  camera_.height = options_.height;
  camera_.fx = options_.fx > 0 ? options_.fx : 0.5 * options_.width / std::tan(0.5 * options_.hfov_deg * kDeg);
  camera_.fy = options_.fy > 0 ? options_.fy : camera_.fx;
  camera_.cx = 0.5 * (options_.width - 1);
  camera_.cy = 0.5 * (options_.height - 1);

  // SARAScope depth sensor: 224x171 pixels, 62x45 degrees.
  tof_camera_.width = 224;
  tof_camera_.height = 171;
  tof_camera_.fx = 112.0 / std::tan(31.0 * kDeg);
  tof_camera_.fy = 85.5 / std::tan(22.5 * kDeg);
  tof_camera_.cx = 111.5;
  tof_camera_.cy = 85.0;
  // The depth sensor sits between the stereo cameras, 9 mm below, slightly rotated.
  T_colour_tof_ = Eigen::Isometry3d::Identity();
  T_colour_tof_.linear() = (Eigen::AngleAxisd(1.5 * kDeg, Eigen::Vector3d::UnitX()) *
                            Eigen::AngleAxisd(-1.0 * kDeg, Eigen::Vector3d::UnitY()))
                               .toRotationMatrix();
  T_colour_tof_.translation() = Eigen::Vector3d(0.5 * options_.baseline_m, 0.009, 0.0);

  if (any_camera_effect(options_.camera_effects)) effects_.emplace(options_.camera_effects, camera_);
  if (options_.kinematic_bias.enabled) kinematic_bias_.emplace(options_.kinematic_bias, options_.seed);
  if (options_.shading.enabled) texture_.build_relief(options_.shading.relief, options_.seed);

  instrument_label_ = surgical_label_id("instrument");
  catheter_label_ = surgical_label_id("catheter");
  if (options_.catheter.enabled) catheter_.emplace(options_.catheter, scene_);

  mesh_ = scene_.mesh();
  const std::size_t n = mesh_.vertices.size();
  tissue_uv_.resize(n);
  tissue_albedo_.resize(n);
  mesh_.colours_rgb.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    tissue_uv_[i] = texture_.uv(mesh_.vertices[i].x(), mesh_.vertices[i].y());
    tissue_albedo_[i] = texture_.sample(tissue_uv_[i].x(), tissue_uv_[i].y());
    const Eigen::Vector3f& c = tissue_albedo_[i];
    mesh_.colours_rgb[i] = {static_cast<std::uint8_t>(c[2]), static_cast<std::uint8_t>(c[1]),
                            static_cast<std::uint8_t>(c[0])};
  }

  std::vector<int> ids(n);
  std::iota(ids.begin(), ids.end(), 0);
  std::mt19937_64 rng = stream_rng(options_.seed, 0, kPoints);
  const std::size_t m = std::min(n, static_cast<std::size_t>(std::max(0, options_.gt_points)));
  for (std::size_t i = 0; i < m; ++i) {
    std::uniform_int_distribution<std::size_t> pick(i, n - 1);
    std::swap(ids[i], ids[pick(rng)]);
  }
  gt_ids_.assign(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(m));
  std::sort(gt_ids_.begin(), gt_ids_.end());
}

Eigen::Isometry3d SyntheticEndoscope::T_left_right() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation().x() = options_.baseline_m;
  return T;
}

double SyntheticEndoscope::phase_noise(std::uint64_t k) const {
  if (options_.breathing.phase_noise_std_rad <= 0) return 0.0;
  std::mt19937_64 rng = stream_rng(options_.seed, k, kPhase);
  return std::normal_distribution<double>(0.0, options_.breathing.phase_noise_std_rad)(rng);
}

CameraPose SyntheticEndoscope::kinematic_pose(std::uint64_t k) const {
  CameraPose pose;
  pose.timestamp = timestamp(k);
  const Eigen::Isometry3d gt = groundtruth_pose(k);
  std::mt19937_64 rng = stream_rng(options_.seed, k, kKinematics);
  const double sr = options_.kinematic_rotation_std_deg * kDeg, st = options_.kinematic_translation_std_m;
  std::normal_distribution<double> nr(0.0, sr > 0 ? sr : 1.0), nt(0.0, st > 0 ? st : 1.0);
  Eigen::Vector3d rot = Eigen::Vector3d::Zero(), trans = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) rot[i] = sr > 0 ? nr(rng) : 0.0;
  for (int i = 0; i < 3; ++i) trans[i] = st > 0 ? nt(rng) : 0.0;
  pose.T_world_camera = gt;
  if (rot.norm() > 0) pose.T_world_camera.linear() = gt.linear() * Eigen::AngleAxisd(rot.norm(), rot.normalized());
  pose.T_world_camera.translation() += trans;
  pose.covariance.diagonal() << sr * sr, sr * sr, sr * sr, st * st, st * st, st * st;
  if (kinematic_bias_) {
    // The arm's error drifts; what it publishes is its datasheet value, not this generator's noise.
    pose.T_world_camera = kinematic_bias_->apply(pose.T_world_camera, pose.timestamp);
    pose.covariance = kinematic_bias_->nominal_covariance();
  }
  return pose;
}

void SyntheticEndoscope::build_world(std::uint64_t k, World& world) const {
  const double t = timestamp(k);
  scene_.deform(t, phase_noise(k), world.vertices);
  world.tissue_vertices = world.vertices.size();
  world.normals = scene_.mesh().normals;
  world.triangles = scene_.mesh().triangles;
  world.material.assign(world.tissue_vertices, Geometry::kTissue);
  if (instruments_.count() == 0 && !catheter_) return;
  Geometry tools;
  instruments_.build(t, tools);
  world.tool_uv = tools.uv;
  world.tool_part = tools.part;
  if (catheter_) {
    world.catheter_first = world.vertices.size() + tools.vertices.size();
    catheter_->build(t, scene_.breathing_offset(t, phase_noise(k)), tools, world.catheter_uv);
  }
  const int offset = static_cast<int>(world.vertices.size());
  world.vertices.insert(world.vertices.end(), tools.vertices.begin(), tools.vertices.end());
  world.normals.insert(world.normals.end(), tools.normals.begin(), tools.normals.end());
  world.material.insert(world.material.end(), tools.material.begin(), tools.material.end());
  for (const Eigen::Vector3i& tri : tools.triangles) world.triangles.push_back(tri + Eigen::Vector3i::Constant(offset));
}

namespace {

void to_camera(const std::vector<Eigen::Vector3f>& world, const Eigen::Isometry3d& T_world_camera,
               std::vector<Eigen::Vector3f>& out) {
  const Eigen::Isometry3d T = T_world_camera.inverse();
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  out.resize(world.size());
  for (std::size_t i = 0; i < world.size(); ++i) out[i] = R * world[i] + t;
}

}  // namespace

void SyntheticEndoscope::render_colour(const World& world, const Eigen::Isometry3d& T_world_camera,
                                       const CameraModel& camera, cv::Mat& image, cv::Mat* depth, cv::Mat* labels,
                                       cv::Mat* mask) const {
  std::vector<Eigen::Vector3f> vc;
  to_camera(world.vertices, T_world_camera, vc);
  RasterBuffers rb;
  rasterize(camera, vc, world.triangles, rb);

  // Per-vertex lighting: a headlight at the camera (diffuse with distance falloff, Blinn-Phong highlight).
  const std::size_t n = world.vertices.size();
  std::vector<float> shade(n), spec(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float dist = vc[i].norm();
    if (dist <= 0) {
      shade[i] = spec[i] = 0;
      continue;
    }
    // The normal in the camera frame against the direction to the camera (-vc).
    const Eigen::Vector3f nc = T_world_camera.linear().transpose().cast<float>() * world.normals[i];
    const float ndl = std::max(0.0f, -nc.dot(vc[i]) / dist);
    const float atten = std::clamp((0.08f / dist) * (0.08f / dist), 0.35f, 1.3f);
    shade[i] = 0.22f + 0.9f * ndl * atten;
    const std::uint8_t m = world.material[i];
    const float ks =
        m == Geometry::kTissue ? 0.55f : (m == Geometry::kJaw ? 0.9f : (m == Geometry::kCatheter ? 0.4f : 0.6f));
    spec[i] = options_.specular ? ks * std::pow(ndl, 60.0f) * std::min(atten, 1.0f) : 0.0f;
  }

  image.create(camera.height, camera.width, CV_8UC3);
  if (labels) labels->create(camera.height, camera.width, CV_8UC1);
  if (mask) mask->create(camera.height, camera.width, CV_8UC1);
  const auto& tissue_labels = scene_.mesh().labels;
  const std::uint8_t background = static_cast<std::uint8_t>(surgical_label_id("background"));
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const int* ids = rb.tri.ptr<int>(y);
      const cv::Vec2f* bary = rb.bary.ptr<cv::Vec2f>(y);
      cv::Vec3b* px = image.ptr<cv::Vec3b>(y);
      std::uint8_t* lab = labels ? labels->ptr<std::uint8_t>(y) : nullptr;
      std::uint8_t* msk = mask ? mask->ptr<std::uint8_t>(y) : nullptr;
      for (int x = 0; x < camera.width; ++x) {
        if (ids[x] < 0) {
          px[x] = cv::Vec3b(0, 0, 0);
          if (lab) lab[x] = background;
          if (msk) msk[x] = 0;
          continue;
        }
        const Eigen::Vector3i& tri = world.triangles[static_cast<std::size_t>(ids[x])];
        const float w1 = bary[x][0], w2 = bary[x][1], w0 = 1.0f - w1 - w2;
        const std::size_t a = tri[0], b = tri[1], c = tri[2];
        const std::uint8_t material = world.material[a];
        Eigen::Vector3f albedo;
        if (material == Geometry::kTissue) {
          const Eigen::Vector2f uv = w0 * tissue_uv_[a] + w1 * tissue_uv_[b] + w2 * tissue_uv_[c];
          albedo = texture_.sample(uv.x(), uv.y());
        } else if (material == Geometry::kCatheter) {
          const std::size_t o = world.catheter_first;
          const Eigen::Vector2f sa =
              w0 * world.catheter_uv[a - o] + w1 * world.catheter_uv[b - o] + w2 * world.catheter_uv[c - o];
          albedo = catheter_->albedo(sa.x(), sa.y());
        } else {
          albedo = material == Geometry::kJaw ? kJawColour : kShaftColour;
        }
        const float s = w0 * shade[a] + w1 * shade[b] + w2 * shade[c];
        const float h = 255.0f * (w0 * spec[a] + w1 * spec[b] + w2 * spec[c]);
        px[x] = cv::Vec3b(cv::saturate_cast<std::uint8_t>(albedo[0] * s + h),
                          cv::saturate_cast<std::uint8_t>(albedo[1] * s + h),
                          cv::saturate_cast<std::uint8_t>(albedo[2] * s + h));
        write_pixel_truth(material, a, b, c, w0, w1, w2, tissue_labels, catheter_label_, instrument_label_,
                          lab ? lab + x : nullptr, msk ? msk + x : nullptr);
      }
    }
  });
  if (depth) *depth = rb.depth;
}

namespace {

/// The surface normal at a pixel (camera frame), interpolated, and `relief` the
/// same tilted by the tissue's micro-relief slope (world x, y).
inline void surface_normals(const std::vector<Eigen::Vector3f>& nc, std::size_t a, std::size_t b, std::size_t c,
                            float w0, float w1, float w2, const Eigen::Vector2f& slope, const Eigen::Matrix3f& R_cw,
                            Eigen::Vector3f& n, Eigen::Vector3f& relief) {
  n = w0 * nc[a] + w1 * nc[b] + w2 * nc[c];
  n *= 1.0f / std::sqrt(n.squaredNorm());
  if (slope.isZero()) {
    relief = n;
    return;
  }
  relief = n - slope.x() * R_cw.col(0) - slope.y() * R_cw.col(1);
  relief *= 1.0f / std::sqrt(relief.squaredNorm());
}

}  // namespace

Eigen::Vector3f SyntheticEndoscope::tool_albedo(const World& world, std::size_t a, std::size_t b, std::size_t c,
                                                float w0, float w1, float w2, std::uint8_t material,
                                                SurfaceLook& look) const {
  const std::size_t o = world.tissue_vertices;
  const bool textured =
      a >= o && a - o < world.tool_uv.size() && b - o < world.tool_uv.size() && c - o < world.tool_uv.size();
  if (material == Geometry::kJaw) {
    look = {1.0f, 22.0f};  // polished steel: a bright, broad streak
    return textured ? instruments_.texture().jaw() : kJawColour;
  }
  if (!textured) {
    look = {0.6f, 60.0f};
    return kShaftColour;
  }
  const Eigen::Vector2f uv = w0 * world.tool_uv[a - o] + w1 * world.tool_uv[b - o] + w2 * world.tool_uv[c - o];
  const ToolStyle style = instruments_.style(world.tool_part[a - o]);
  look = ToolTexture::metal(style, uv.x()) ? SurfaceLook{0.85f, 30.0f} : SurfaceLook{0.45f, 80.0f};
  return instruments_.texture().shaft(style, uv.x(), uv.y());
}

void SyntheticEndoscope::shade_pixels(const World& world, const Eigen::Isometry3d& T_world_camera,
                                      const CameraModel& camera, cv::Mat& image, cv::Mat& depth, cv::Mat* labels,
                                      cv::Mat* mask, cv::Mat* specular) const {
  std::vector<Eigen::Vector3f> vc;
  to_camera(world.vertices, T_world_camera, vc);
  RasterBuffers rb;
  rasterize(camera, vc, world.triangles, rb);
  const Eigen::Matrix3f R_cw = T_world_camera.linear().transpose().cast<float>();
  std::vector<Eigen::Vector3f> nc(world.normals.size());
  for (std::size_t i = 0; i < nc.size(); ++i) nc[i] = R_cw * world.normals[i];
  const Eigen::Vector3f light = options_.shading.light_offset_m.cast<float>();
  std::optional<ShadowMap> shadow;
  if (options_.shading.shadows) shadow.emplace(vc, world.triangles, light);
  const SurfaceLook tissue{static_cast<float>(options_.shading.tissue_specular),
                           static_cast<float>(options_.shading.tissue_shininess)};

  image.create(camera.height, camera.width, CV_8UC3);
  if (labels) labels->create(camera.height, camera.width, CV_8UC1);
  if (mask) mask->create(camera.height, camera.width, CV_8UC1);
  if (specular) specular->create(camera.height, camera.width, CV_32FC1);
  const auto& tissue_labels = scene_.mesh().labels;
  const std::uint8_t background = static_cast<std::uint8_t>(surgical_label_id("background"));
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const int* ids = rb.tri.ptr<int>(y);
      const cv::Vec2f* bary = rb.bary.ptr<cv::Vec2f>(y);
      const float* z = rb.depth.ptr<float>(y);
      cv::Vec3b* px = image.ptr<cv::Vec3b>(y);
      std::uint8_t* lab = labels ? labels->ptr<std::uint8_t>(y) : nullptr;
      std::uint8_t* msk = mask ? mask->ptr<std::uint8_t>(y) : nullptr;
      float* spc = specular ? specular->ptr<float>(y) : nullptr;
      for (int x = 0; x < camera.width; ++x) {
        if (ids[x] < 0) {
          px[x] = cv::Vec3b(0, 0, 0);
          if (lab) lab[x] = background;
          if (msk) msk[x] = 0;
          if (spc) spc[x] = 0;
          continue;
        }
        const Eigen::Vector3i& tri = world.triangles[static_cast<std::size_t>(ids[x])];
        const float w1 = bary[x][0], w2 = bary[x][1], w0 = 1.0f - w1 - w2;
        const std::size_t a = tri[0], b = tri[1], c = tri[2];
        const std::uint8_t material = world.material[a];
        Eigen::Vector3f albedo;
        SurfaceLook look = tissue;
        Eigen::Vector2f slope = Eigen::Vector2f::Zero();
        if (material == Geometry::kTissue) {
          const Eigen::Vector2f uv = w0 * tissue_uv_[a] + w1 * tissue_uv_[b] + w2 * tissue_uv_[c];
          albedo = texture_.sample(uv.x(), uv.y());
          slope = texture_.relief_slope(uv.x(), uv.y());
        } else if (material == Geometry::kCatheter) {
          const std::size_t o = world.catheter_first;
          const Eigen::Vector2f sa =
              w0 * world.catheter_uv[a - o] + w1 * world.catheter_uv[b - o] + w2 * world.catheter_uv[c - o];
          albedo = catheter_->albedo(sa.x(), sa.y());
          look = {0.4f, 60.0f};
        } else {
          albedo = tool_albedo(world, a, b, c, w0, w1, w2, material, look);
        }
        const Eigen::Vector3f p = camera.unproject(x, y, z[x]).cast<float>();  // the visible point, camera frame
        Eigen::Vector3f n, ns;
        surface_normals(nc, a, b, c, w0, w1, w2, slope, R_cw, n, ns);
        const Lighting lit = light_point(p, n, light, look, ns);
        const float vis = shadow ? shadow->visibility(p, n) : 1.0f;
        // Ambient: light scattered inside the cavity, so shadows are not black.
        const float s = 0.2f + 0.95f * lit.diffuse * vis;
        const float h = look.specular * lit.specular * vis;
        px[x] = cv::Vec3b(cv::saturate_cast<std::uint8_t>(albedo[0] * s + 255.0f * h),
                          cv::saturate_cast<std::uint8_t>(albedo[1] * s + 255.0f * h),
                          cv::saturate_cast<std::uint8_t>(albedo[2] * s + 255.0f * h));
        if (spc) spc[x] = h;
        write_pixel_truth(material, a, b, c, w0, w1, w2, tissue_labels, catheter_label_, instrument_label_,
                          lab ? lab + x : nullptr, msk ? msk + x : nullptr);
      }
    }
  });
  depth = rb.depth;
}

void SyntheticEndoscope::render_realistic(const World& world, const Eigen::Isometry3d& T_wc,
                                          const Eigen::Isometry3d& T_open, double t, std::uint64_t noise_seed,
                                          cv::Mat& image, cv::Mat& depth, cv::Mat* labels, cv::Mat* mask,
                                          cv::Mat* specular) const {
  const CameraModel& cam = effects_ ? effects_->render_camera() : camera_;
  if (options_.shading.enabled) {
    shade_pixels(world, T_wc, cam, image, depth, labels, mask, specular);
  } else {
    render_colour(world, T_wc, cam, image, &depth, labels, mask);
    if (specular) *specular = cv::Mat::zeros(image.size(), CV_32FC1);
  }
  if (!effects_) return;
  const CameraEffectsOptions& e = options_.camera_effects;
  if (e.motion_blur) CameraEffects::motion_blur(image, effects_->motion_flow(depth, T_open.inverse() * T_wc));
  if (effects_->distorts()) {
    image = effects_->distort(image, false);
    depth = effects_->distort(depth, true);
    if (labels) *labels = effects_->distort(*labels, true);
    if (mask) *mask = effects_->distort(*mask, true);
    if (specular) *specular = effects_->distort(*specular, true);
  }
  if (e.noise || e.vignetting || e.auto_exposure)
    effects_->expose(image, effects_->exposure_gain(image, t), noise_seed);
}

cv::Mat SyntheticEndoscope::render_tof(const World& world, const Eigen::Isometry3d& T_world_camera,
                                       std::uint64_t k) const {
  std::vector<Eigen::Vector3f> vc;
  to_camera(world.vertices, T_world_camera, vc);
  RasterBuffers rb;
  rasterize(tof_camera_, vc, world.triangles, rb);
  cv::Mat depth = rb.depth;
  if (options_.depth_noise.enabled) {
    const float lo = static_cast<float>(options_.tof_min_range_m), hi = static_cast<float>(options_.tof_max_range_m);
    depth.setTo(0.0f, (depth < lo) | (depth > hi));
    // Holes where the ToF's own illuminator (at its lens) saturates on wet tissue and metal.
    const Eigen::Matrix3f R_cw = T_world_camera.linear().transpose().cast<float>();
    std::vector<Eigen::Vector3f> nc(world.normals.size());
    for (std::size_t i = 0; i < nc.size(); ++i) nc[i] = R_cw * world.normals[i];
    cv::Mat specular(depth.size(), CV_32FC1, cv::Scalar(0));
    const SurfaceLook wet{1.0f, static_cast<float>(3.0 * options_.shading.tissue_shininess)};
    for (int y = 0; y < depth.rows; ++y) {
      const int* ids = rb.tri.ptr<int>(y);
      const cv::Vec2f* bary = rb.bary.ptr<cv::Vec2f>(y);
      for (int x = 0; x < depth.cols; ++x) {
        const float z = depth.at<float>(y, x);
        if (ids[x] < 0 || z <= 0) continue;
        const Eigen::Vector3i& tri = world.triangles[static_cast<std::size_t>(ids[x])];
        const float w1 = bary[x][0], w2 = bary[x][1], w0 = 1.0f - w1 - w2;
        Eigen::Vector2f slope = Eigen::Vector2f::Zero();
        if (world.material[tri[0]] == Geometry::kTissue) {
          const Eigen::Vector2f uv = w0 * tissue_uv_[tri[0]] + w1 * tissue_uv_[tri[1]] + w2 * tissue_uv_[tri[2]];
          slope = texture_.relief_slope(uv.x(), uv.y());
        }
        Eigen::Vector3f n, ns;
        surface_normals(nc, tri[0], tri[1], tri[2], w0, w1, w2, slope, R_cw, n, ns);
        const Eigen::Vector3f p = tof_camera_.unproject(x, y, z).cast<float>();
        specular.at<float>(y, x) = light_point(p, n, Eigen::Vector3f::Zero(), wet, ns).specular;
      }
    }
    DepthNoiseModel model = options_.depth_noise.tof;
    model.std_at_reference_m = options_.tof_noise_std_m;
    std::mt19937_64 rng = stream_rng(options_.seed, k, kTofRealistic);
    apply_depth_noise(depth, specular, model, rng);
    return depth;
  }
  std::mt19937_64 rng = stream_rng(options_.seed, k, kTof);
  std::normal_distribution<float> noise(0.0f, static_cast<float>(std::max(options_.tof_noise_std_m, 1e-12)));
  const bool noisy = options_.tof_noise_std_m > 0;
  const float lo = static_cast<float>(options_.tof_min_range_m), hi = static_cast<float>(options_.tof_max_range_m);
  for (int y = 0; y < depth.rows; ++y) {
    float* d = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      if (d[x] <= 0) continue;
      // Range limits apply to the true distance along the axis; noise is added to valid pixels.
      if (d[x] < lo || d[x] > hi) {
        d[x] = 0;
        continue;
      }
      if (noisy) d[x] = std::max(0.0f, d[x] + noise(rng));
    }
  }
  return depth;
}

SyntheticSample SyntheticEndoscope::render(std::uint64_t k) const {
  SyntheticSample s;
  const double t = timestamp(k);
  World world;
  build_world(k, world);
  const Eigen::Isometry3d T_wc = groundtruth_pose(k);

  Frame& f = s.frame;
  f.timestamp = t;
  f.index = k;
  f.source = "synthetic_endoscope";
  f.camera = camera();
  cv::Mat specular;  // highlights of the left image: holes in the RGB-D depth
  if (options_.shading.enabled || effects_) {
    const Eigen::Isometry3d T_open = groundtruth_pose_at(t - options_.camera_effects.exposure_s);
    render_realistic(world, T_wc, T_open, t, stream_rng(options_.seed, k, kImageNoise)(), f.image, f.depth, &f.labels,
                     &f.mask, &specular);
    if (options_.stereo) {
      f.camera_right = camera();
      f.T_left_right = T_left_right();
      cv::Mat right_depth;
      render_realistic(world, T_wc * f.T_left_right, T_open * f.T_left_right, t,
                       stream_rng(options_.seed, k, kRightNoise)(), f.right, right_depth, nullptr, nullptr, nullptr);
    }
  } else {
    render_colour(world, T_wc, camera_, f.image, &f.depth, &f.labels, &f.mask);
    if (options_.stereo) {
      f.camera_right = camera_;
      f.T_left_right = T_left_right();
      render_colour(world, T_wc * f.T_left_right, camera_, f.right, nullptr, nullptr, nullptr);
    }
  }
  s.depth_truth = f.depth;
  if (options_.depth_noise.enabled) {
    // The RGB-D measurement; the truth stays in depth_truth.
    f.depth = s.depth_truth.clone();
    std::mt19937_64 rng = stream_rng(options_.seed, k, kDepthNoise);
    apply_depth_noise(f.depth, specular, options_.depth_noise.rgbd, rng);
  }
  // The view interrupted (the truth in depth_truth stays: evaluation still knows the scene).
  apply_interruption(options_.interruption, t, motion_.insertion(t), options_.seed, instrument_label_, f);

  if (options_.tof) {
    s.tof.timestamp = t;
    s.tof.index = k;
    s.tof.source = "synthetic_endoscope/tof";
    s.tof.camera = tof_camera_;
    // Not a stereo pair: T_left_right is the ToF camera's pose in the colour (left) camera's frame.
    s.tof.T_left_right = T_colour_tof_;
    s.tof.depth = render_tof(world, T_wc * T_colour_tof_, k);
    if (lens_blind(options_.interruption, t, motion_.insertion(t))) s.tof.depth.setTo(0.0f);  // its own buffer
  }

  s.groundtruth.timestamp = t;
  s.groundtruth.T_world_camera = T_wc;
  s.kinematics = kinematic_pose(k);

  auto cloud = std::make_shared<PointCloud::Cloud>();
  cloud->reserve(gt_ids_.size());
  s.points.labels.reserve(gt_ids_.size());
  for (int id : gt_ids_) {
    const auto i = static_cast<std::size_t>(id);
    PointCloud::Point p;
    p.x = world.vertices[i].x();
    p.y = world.vertices[i].y();
    p.z = world.vertices[i].z();
    p.normal_x = world.normals[i].x();
    p.normal_y = world.normals[i].y();
    p.normal_z = world.normals[i].z();
    p.b = static_cast<std::uint8_t>(tissue_albedo_[i][0]);
    p.g = static_cast<std::uint8_t>(tissue_albedo_[i][1]);
    p.r = static_cast<std::uint8_t>(tissue_albedo_[i][2]);
    cloud->push_back(p);
    s.points.labels.push_back(scene_.mesh().labels[i]);
  }
  s.points.timestamp = t;
  s.points.points = cloud;
  s.points.has_normals = true;  // the undeformed normals: breathing translates locally
  s.points.frame = "world";
  s.catheter = catheter_truth(k);
  return s;
}

std::optional<CatheterTruth> SyntheticEndoscope::catheter_truth(std::uint64_t k) const {
  if (!catheter_) return std::nullopt;
  const double t = timestamp(k);
  return catheter_->truth(t, scene_.breathing_offset(t, phase_noise(k)));
}

}  // namespace mspipe::synthetic
