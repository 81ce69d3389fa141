#include "path_scene.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <string>

#include <opencv2/imgproc.hpp>

#include "features/stereo_matching.hpp"
#include "geometry/sim3.hpp"
#include "rasterizer.hpp"
#include "tracking/orb_matcher.hpp"

namespace mspipe::slam::testing {

namespace {
constexpr double kDeg = M_PI / 180.0;

synthetic::TextureOptions texture_options(std::uint64_t seed) {
  synthetic::TextureOptions t;
  t.seed = seed;
  return t;
}
}  // namespace

PathRenderer::PathRenderer(std::uint64_t texture_seed, int width, int height, double hfov_deg)
    : scene_(synthetic::SceneOptions{}), texture_(scene_, texture_options(texture_seed)) {
  camera_.width = width;
  camera_.height = height;
  camera_.fx = camera_.fy = 0.5 * width / std::tan(0.5 * hfov_deg * kDeg);
  camera_.cx = 0.5 * (width - 1);
  camera_.cy = 0.5 * (height - 1);
  const auto& vertices = scene_.mesh().vertices;
  uv_.reserve(vertices.size());
  for (const Eigen::Vector3f& v : vertices) uv_.push_back(texture_.uv(v.x(), v.y()));
}

void PathRenderer::render(const Eigen::Isometry3d& T_world_camera, cv::Mat* colour, cv::Mat* depth) const {
  const TriangleMesh& mesh = scene_.mesh();
  const Eigen::Isometry3d T_cw = T_world_camera.inverse();
  const Eigen::Matrix3f R = T_cw.linear().cast<float>();
  const Eigen::Vector3f t = T_cw.translation().cast<float>();
  std::vector<Eigen::Vector3f> vc(mesh.vertices.size());
  std::vector<float> shade(mesh.vertices.size());
  for (std::size_t i = 0; i < vc.size(); ++i) {
    vc[i] = R * mesh.vertices[i] + t;
    // A headlight: diffuse with a gentle distance falloff.
    const float dist = vc[i].norm();
    const Eigen::Vector3f n = R * mesh.normals[i];
    const float ndl = dist > 0 ? std::max(0.0f, -n.dot(vc[i]) / dist) : 0.0f;
    shade[i] = 0.25f + 0.85f * ndl * std::clamp((0.08f / dist) * (0.08f / dist), 0.4f, 1.3f);
  }
  synthetic::RasterBuffers rb;
  synthetic::rasterize(camera_, vc, mesh.triangles, rb);
  colour->create(camera_.height, camera_.width, CV_8UC3);
  for (int y = 0; y < camera_.height; ++y) {
    const int* ids = rb.tri.ptr<int>(y);
    const cv::Vec2f* bary = rb.bary.ptr<cv::Vec2f>(y);
    cv::Vec3b* px = colour->ptr<cv::Vec3b>(y);
    for (int x = 0; x < camera_.width; ++x) {
      if (ids[x] < 0) {
        px[x] = cv::Vec3b(0, 0, 0);
        continue;
      }
      const Eigen::Vector3i& tri = mesh.triangles[static_cast<std::size_t>(ids[x])];
      const float w1 = bary[x][0], w2 = bary[x][1], w0 = 1.0f - w1 - w2;
      const auto a = static_cast<std::size_t>(tri[0]), b = static_cast<std::size_t>(tri[1]),
                 c = static_cast<std::size_t>(tri[2]);
      const Eigen::Vector2f uv = w0 * uv_[a] + w1 * uv_[b] + w2 * uv_[c];
      const Eigen::Vector3f albedo = texture_.sample(uv.x(), uv.y());
      const float s = w0 * shade[a] + w1 * shade[b] + w2 * shade[c];
      px[x] = cv::Vec3b(cv::saturate_cast<std::uint8_t>(albedo[0] * s), cv::saturate_cast<std::uint8_t>(albedo[1] * s),
                        cv::saturate_cast<std::uint8_t>(albedo[2] * s));
    }
  }
  if (depth) *depth = rb.depth;
}

Eigen::Isometry3d LoopPath::pose(double theta, double dz, double roll_deg) const {
  const double turns = theta / (2 * M_PI);
  // Looking straight down: camera x along world x, y along -y, z along -z.
  Eigen::Matrix3d down;
  down.col(0) = Eigen::Vector3d::UnitX();
  down.col(1) = -Eigen::Vector3d::UnitY();
  down.col(2) = -Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d wobble =
      (Eigen::AngleAxisd(wobble_deg * kDeg * std::sin(theta), Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(wobble_deg * kDeg * std::cos(2 * theta), Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd((roll_deg + roll_per_turn_deg * turns) * kDeg, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = down * wobble;
  T.translation() = Eigen::Vector3d(a * std::cos(theta), b * std::sin(theta), height + climb_per_turn * turns + dz);
  return T;
}

const BowVocabulary& test_vocabulary() {
  static const BowVocabulary vocabulary = [] {
    const std::string committed = std::string(MSPIPE_SOURCE_DIR) + "/plugins/slam/vocabulary/orb_k10_l4.msvoc";
    if (std::ifstream(committed).good()) return BowVocabulary::load(committed);
    const PathRenderer renderer(7);
    std::vector<cv::Mat> descriptors;
    // Views all over the cavity floor at several heights and turns.
    for (int i = 0; i < 36; ++i) {
      LoopPath path;
      path.a = 0.02 + 0.01 * (i % 3);
      path.b = 0.016 + 0.008 * (i % 3);
      cv::Mat colour, grey;
      renderer.render(path.pose(2 * M_PI * i / 36.0, 0.005 * ((i % 5) - 2), 10.0 * i), &colour, nullptr);
      cv::cvtColor(colour, grey, cv::COLOR_BGR2GRAY);
      descriptors.push_back(test_extractor().extract(grey).descriptors);
    }
    VocabularyTrainingOptions o;
    o.branching = 10;
    o.depth = 4;
    o.seed = 3;
    return BowVocabulary::train(descriptors, o);
  }();
  return vocabulary;
}

const PathRenderer& test_renderer() {
  static const PathRenderer renderer(1);
  return renderer;
}

const RenderedView& render_on_path(const LoopPath& path, double theta, double dz, double roll_deg) {
  static std::mutex mutex;
  static std::map<std::vector<double>, std::unique_ptr<RenderedView>> cache;
  const std::vector<double> key{
      path.a, path.b, path.height, path.wobble_deg, path.climb_per_turn, path.roll_per_turn_deg, theta, dz, roll_deg};
  std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[key];
  if (!slot) {
    slot = std::make_unique<RenderedView>();
    slot->T_world_camera = path.pose(theta, dz, roll_deg);
    test_renderer().render(slot->T_world_camera, &slot->colour, &slot->depth);
  }
  return *slot;
}

std::shared_ptr<const SlamCamera> test_camera(const CameraModel& model, double baseline_m) {
  return std::make_shared<const SlamCamera>(make_slam_camera(model, baseline_m, 40.0));
}

std::shared_ptr<const ScalePyramid> test_pyramid() {
  static const auto pyramid = std::make_shared<const ScalePyramid>(ScalePyramid::make(8, 1.2));
  return pyramid;
}

const OrbExtractor& test_extractor() {
  static const OrbExtractor extractor{OrbExtractorOptions{}};
  return extractor;
}

SlamFrame make_frame(std::uint64_t id, double timestamp, const cv::Mat& colour, const cv::Mat& depth,
                     const std::shared_ptr<const SlamCamera>& camera) {
  FrameImages images;
  cv::cvtColor(colour, images.grey, cv::COLOR_BGR2GRAY);
  images.colour = colour;
  images.depth = depth;
  return make_slam_frame(id, timestamp, images, camera, test_pyramid(), test_extractor(), nullptr, nullptr);
}

GroundTruthMapper::GroundTruthMapper(Map& map, const BowVocabulary& vocabulary, std::size_t window)
    : map_(map), vocabulary_(vocabulary), window_(window) {}

namespace {

// Depth at a keypoint when the surface around it is smooth (no silhouette).
bool smooth_depth(const cv::Mat& depth, const cv::Point2f& p, double* z) {
  const int u = static_cast<int>(std::lround(p.x)), v = static_cast<int>(std::lround(p.y));
  if (u < 1 || v < 1 || u >= depth.cols - 1 || v >= depth.rows - 1) return false;
  float lo = std::numeric_limits<float>::max(), hi = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const float d = depth.at<float>(v + dy, u + dx);
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  if (!(lo > 0) || hi - lo > 0.002f) return false;
  // Bilinear at the sub-pixel position.
  const double fx = p.x - std::floor(p.x), fy = p.y - std::floor(p.y);
  const int x0 = static_cast<int>(std::floor(p.x)), y0 = static_cast<int>(std::floor(p.y));
  *z = (1 - fx) * (1 - fy) * depth.at<float>(y0, x0) + fx * (1 - fy) * depth.at<float>(y0, x0 + 1) +
       (1 - fx) * fy * depth.at<float>(y0 + 1, x0) + fx * fy * depth.at<float>(y0 + 1, x0 + 1);
  return true;
}

Eigen::Isometry3d apply(const Sim3& S, const Eigen::Isometry3d& T_world_camera) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = S.R * T_world_camera.linear();
  T.translation() = S * T_world_camera.translation();
  return T;
}

}  // namespace

KeyFramePtr GroundTruthMapper::add(SlamFrame frame, const cv::Mat& depth, const Eigen::Isometry3d& T_world_camera,
                                   const Sim3& increment) {
  std::lock_guard<std::mutex> lock(map_.mutex());
  // The previous keyframe's frame of reference, from the points it created.
  Sim3 anchor;
  if (!recent_.empty()) {
    const KeyFramePtr& last = recent_.back();
    std::vector<Eigen::Vector3d> from, to;
    for (const MapPointPtr& p : last->live_points())
      if (p->first_keyframe_id == last->id) {
        from.push_back(point_truth_.at(p->id));
        to.push_back(p->position);
      }
    if (from.size() >= 10) anchor = estimate_sim3(to, from, false);
  }
  const Sim3 drift = increment * anchor;
  frame.set_pose(apply(drift, T_world_camera).inverse());
  frame.features.compute_bow(vocabulary_);
  std::fill(frame.points.begin(), frame.points.end(), nullptr);
  auto kf = std::make_shared<KeyFrame>(map_.new_keyframe_id(), frame);
  truth_[kf->id] = T_world_camera;
  const SlamCamera& cam = *kf->camera;
  const ScalePyramid& pyr = *kf->pyramid;
  const FeatureSet& f = kf->features;
  const Eigen::Isometry3d T_cw_true = T_world_camera.inverse();

  // Points of the recent keyframes, projected with the true geometry.
  std::map<std::uint64_t, MapPointPtr> window_points;  // by id: a deterministic order
  for (const KeyFramePtr& r : recent_)
    for (const MapPointPtr& p : r->live_points()) window_points.emplace(p->id, p);
  for (const auto& [id, p] : window_points) {
    const Eigen::Vector3d Xc = T_cw_true * point_truth_.at(id);
    if (Xc.z() <= 0) continue;
    const double u = cam.fx * Xc.x() / Xc.z() + cam.cx, v = cam.fy * Xc.y() / Xc.z() + cam.cy;
    if (!cam.in_image(u, v)) continue;
    int best = kOrbThLow + 1, best_idx = -1;
    for (int idx : f.in_area(static_cast<float>(u), static_cast<float>(v), 3.0f * pyr.scale.back())) {
      const cv::KeyPoint& kp = f.keys_un[static_cast<std::size_t>(idx)];
      const double r = 3.0 * pyr.scale[static_cast<std::size_t>(kp.octave)];
      if (std::hypot(kp.pt.x - u, kp.pt.y - v) > r || kf->points[static_cast<std::size_t>(idx)]) continue;
      const int d = descriptor_distance(p->descriptor, f.descriptors.row(idx));
      if (d < best) {
        best = d;
        best_idx = idx;
      }
    }
    if (best_idx >= 0) map_.add_observation(p, kf, best_idx);
  }
  // New points where the features have no point yet.
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (kf->points[i]) continue;
    double z = 0;
    if (!smooth_depth(depth, f.keys[i].pt, &z)) continue;
    const cv::Point2f& px = f.keys_un[i].pt;
    const Eigen::Vector3d Xc((px.x - cam.cx) * z / cam.fx, (px.y - cam.cy) * z / cam.fy, z);
    const Eigen::Vector3d X_true = T_world_camera * Xc;
    auto p = std::make_shared<MapPoint>(map_.new_point_id(), drift * X_true, kf, kf->frame_id);
    p->colour = f.colour_at(static_cast<int>(i));
    map_.add_observation(p, kf, static_cast<int>(i));
    map_.add_point(p);
    point_truth_[p->id] = X_true;
  }
  for (const MapPointPtr& p : kf->live_points()) {
    p->update_descriptor();
    p->update_normal_and_depth(pyr);
  }
  if (map_.num_keyframes_in(map_.active_map()) == 0) {  // the first of its map of the Atlas
    kf->origin = true;
    map_.origins.push_back(kf);
  }
  kf->update_connections();
  map_.add_keyframe(kf);
  map_.database().add(kf->id, kf->features.bow);
  recent_.push_back(kf);
  if (recent_.size() > window_) recent_.pop_front();
  return kf;
}

std::vector<KeyFramePtr> build_loop_map(GroundTruthMapper& mapper, const LoopMapOptions& o,
                                        const std::function<void(const KeyFramePtr&)>& after_each) {
  const int n = static_cast<int>(std::lround(o.keyframes_per_turn * o.turns));
  const auto camera = test_camera(test_renderer().camera(), o.rgbd ? 0.08 : 0.0);
  std::vector<KeyFramePtr> out;
  Sim3 previous;
  for (int k = 0; k < n; ++k) {
    const double theta = 2 * M_PI * k / o.keyframes_per_turn;
    const RenderedView& view = render_on_path(o.path, theta);
    const double progress = n > 1 ? static_cast<double>(k) / (n - 1) : 0.0;
    SlamFrame frame =
        make_frame(static_cast<std::uint64_t>(k), 0.1 * k, view.colour, o.rgbd ? view.depth : cv::Mat(), camera);
    const Sim3 now = drift_at(progress, o.drift_angle_deg, o.drift_shift, o.drift_scale);
    out.push_back(mapper.add(std::move(frame), view.depth, view.T_world_camera, now * previous.inverse()));
    previous = now;
    if (after_each) after_each(out.back());
  }
  return out;
}

double ate_rmse(const std::vector<Eigen::Vector3d>& estimate, const std::vector<Eigen::Vector3d>& truth, bool sim3) {
  const auto n = static_cast<Eigen::Index>(estimate.size());
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    src.col(i) = estimate[static_cast<std::size_t>(i)];
    dst.col(i) = truth[static_cast<std::size_t>(i)];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, sim3);
  const Eigen::Matrix3Xd aligned = (T.topLeftCorner<3, 3>() * src).colwise() + T.topRightCorner<3, 1>();
  return std::sqrt((aligned - dst).colwise().squaredNorm().mean());
}

double keyframe_ate(const Map& map, const GroundTruthMapper& mapper, bool sim3) {
  std::lock_guard<std::mutex> lock(map.mutex());
  std::vector<Eigen::Vector3d> estimate, truth;
  for (const KeyFramePtr& k : map.keyframes()) {
    const auto t = mapper.truth().find(k->id);
    if (t == mapper.truth().end()) continue;
    estimate.push_back(k->center());
    truth.push_back(t->second.translation());
  }
  return ate_rmse(estimate, truth, sim3);
}

Sim3 drift_at(double progress, double angle_deg, const Eigen::Vector3d& shift, double scale,
              const Eigen::Vector3d& centre) {
  // Rotation about the vertical through `centre`: p -> R (p - c) + c, then shifted and scaled about c.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(progress * angle_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double s = 1.0 + progress * (scale - 1.0);
  Sim3 S;
  S.s = s;
  S.R = R;
  S.t = centre - s * (R * centre) + progress * shift;
  return S;
}

}  // namespace mspipe::slam::testing
