#include "breathing/breathing_compensation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <utility>

namespace mspipe::slam {

std::string BreathingCompensationOptions::validate() const {
  std::ostringstream why;
  if (!(fit_after_s > 0) || !std::isfinite(fit_after_s))
    why << "fit_after_s = " << fit_after_s << " must be > 0";
  else if (!(refit_every_s > 0) || !std::isfinite(refit_every_s))
    why << "refit_every_s = " << refit_every_s << " must be > 0";
  else if (!(history_s >= fit_after_s))
    why << "history_s = " << history_s << " must be >= fit_after_s (" << fit_after_s << ")";
  else if (field_neighbours < 1)
    why << "field_neighbours = " << field_neighbours << " must be >= 1";
  else if (!(kinematic_smoothing_s >= 0) || !std::isfinite(kinematic_smoothing_s))
    why << "kinematic_smoothing_s = " << kinematic_smoothing_s << " must be >= 0";
  else if (!(arm_translation_sigma_m >= 0) || !(arm_rotation_sigma_deg >= 0))
    why << "arm_translation_sigma_m = " << arm_translation_sigma_m
        << " and arm_rotation_sigma_deg = " << arm_rotation_sigma_deg << " must be >= 0";
  else if (const std::string m = model.validate(); !from_rays && !m.empty())
    why << "model." << m;
  else if (const std::string r = rays.validate(); from_rays && !r.empty())
    why << "rays." << r;
  return why.str();
}

BreathingCompensator::BreathingCompensator(const BreathingCompensationOptions& options) : options_(options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument("BreathingCompensationOptions: " + problem);
}

void BreathingCompensator::record(const SlamFrame& frame, const Eigen::Isometry3d& T_world_camera_measured,
                                  double scale, double translation_sigma, double rotation_sigma_rad) {
  if (!(scale > 0) || !std::isfinite(frame.timestamp)) return;
  const std::size_t k = frames_.size();
  bool any = false;
  if (options_.from_rays) {
    if (!frame.camera || !frame.pyramid) return;
    const PinholeIntrinsics K = frame.camera->intrinsics();
    for (std::size_t i = 0; i < frame.points.size(); ++i) {
      const MapPointPtr& p = frame.points[i];
      if (!p || p->bad() || (i < frame.outliers.size() && frame.outliers[i])) continue;
      const cv::KeyPoint& kp = frame.features.keys_un[i];
      // The pyramid level's position sigma in pixels, over the focal length.
      const double sigma_px = 1.0 / std::sqrt(frame.pyramid->inv_sigma2[static_cast<std::size_t>(kp.octave)]);
      samples_[p->id].push_back(
          {k, Eigen::Vector3d((kp.pt.x - K.cx) / K.fx, (kp.pt.y - K.cy) / K.fy, 1.0), sigma_px / K.fx});
      any = true;
    }
    if (any)
      frames_.push_back({frame.timestamp, T_world_camera_measured, scale,
                         translation_sigma > 0 ? translation_sigma : options_.arm_translation_sigma_m,
                         rotation_sigma_rad > 0 ? rotation_sigma_rad : options_.arm_rotation_sigma_deg * M_PI / 180.0});
    return;
  }
  for (std::size_t i = 0; i < frame.points.size(); ++i) {
    const MapPointPtr& p = frame.points[i];
    if (!p || p->bad() || (i < frame.outliers.size() && frame.outliers[i]) || !frame.features.has_right(i)) continue;
    Eigen::Vector3d X_w;
    if (!frame.unproject(static_cast<int>(i), &X_w)) continue;
    samples_[p->id].push_back({k, frame.T_cw() * X_w, 0.0});
    any = true;
  }
  if (any) frames_.push_back({frame.timestamp, T_world_camera_measured, scale});
}

bool BreathingCompensator::due(double t) const {
  if (frames_.size() <= first_frame_) return false;
  if (last_fit_t_ >= 0) return t - last_fit_t_ >= options_.refit_every_s;
  return t - frames_[first_frame_].t >= options_.fit_after_s;
}

Eigen::Isometry3d BreathingCompensator::smoothed_pose(std::size_t k) const {
  const FrameSample& centre = frames_[k];
  const double w = options_.kinematic_smoothing_s;
  if (w <= 0) return centre.T_world_camera;
  // Least-squares line in time through the window's positions and rotation vectors (relative to the
  // centre frame's rotation), evaluated at the centre: unbiased for a uniformly moving arm, also at
  // the ends of the recording where the window is one-sided.
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Matrix<double, 2, 6> b = Eigen::Matrix<double, 2, 6>::Zero();
  const Eigen::Matrix3d R0 = centre.T_world_camera.linear();
  const auto add = [&](std::size_t j) {
    const FrameSample& f = frames_[j];
    const double dt = f.t - centre.t;
    const Eigen::AngleAxisd aa(R0.transpose() * f.T_world_camera.linear());
    Eigen::Matrix<double, 1, 6> y;
    y << f.T_world_camera.translation().transpose(), (aa.angle() * aa.axis()).transpose();
    const Eigen::Vector2d x(1.0, dt);
    A += x * x.transpose();
    b += x * y;
  };
  for (std::size_t j = k; j >= first_frame_ && centre.t - frames_[j].t <= w; --j) {
    add(j);
    if (j == 0) break;
  }
  for (std::size_t j = k + 1; j < frames_.size() && frames_[j].t - centre.t <= w; ++j) add(j);
  if (std::abs(A.determinant()) < 1e-12) return centre.T_world_camera;  // a single frame
  const Eigen::Matrix<double, 2, 6> coef = A.ldlt().solve(b);
  const Eigen::Matrix<double, 6, 1> at = coef.row(0).transpose();  // value at dt = 0
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = at.head<3>();
  const Eigen::Vector3d rv = at.tail<3>();
  T.linear() = rv.norm() > 0 ? Eigen::Matrix3d(R0 * Eigen::AngleAxisd(rv.norm(), rv.normalized())) : R0;
  return T;
}

RayTracks BreathingCompensator::ray_tracks(std::vector<RayFrame>* frames) const {
  std::vector<Eigen::Isometry3d> poses(frames_.size(), Eigen::Isometry3d::Identity());
  std::vector<int> index(frames_.size(), -1);  // into *frames
  for (std::size_t k = first_frame_; k < frames_.size(); ++k) poses[k] = smoothed_pose(k);
  if (frames) {
    frames->clear();
    for (std::size_t k = first_frame_; k < frames_.size(); ++k) {
      const FrameSample& f = frames_[k];
      if (!(f.translation_sigma > 0 && f.rotation_sigma_rad > 0)) continue;
      index[k] = static_cast<int>(frames->size());
      frames->push_back({f.T_world_camera, f.translation_sigma, f.rotation_sigma_rad});
    }
  }
  RayTracks out;
  for (const auto& [id, samples] : samples_) {
    std::vector<RayObservation> rays;
    for (const PointSample& s : samples)
      if (s.frame >= first_frame_)
        rays.push_back({frames_[s.frame].t, poses[s.frame], s.camera_point.head<2>(), s.sigma, index[s.frame]});
    if (!rays.empty()) out.emplace(id, std::move(rays));
  }
  return out;
}

BreathingTracks BreathingCompensator::tracks(double scale) const {
  BreathingTracks out;
  if (options_.from_rays) {
    for (const auto& [id, rays] : ray_tracks()) {
      const BreathingPoint* bp = model_.find(id);
      if (!bp) continue;  // never analysed: no position to show
      BreathingTrack track;
      for (const RayObservation& r : rays) {
        const Eigen::Vector3d P = model_.predict(id, r.t).value_or(bp->centre);
        const Eigen::Vector3d o = r.T_world_camera.translation();
        const Eigen::Vector3d d = (r.T_world_camera.linear() * Eigen::Vector3d(r.xn.x(), r.xn.y(), 1.0)).normalized();
        track.add(r.t, o + d * d.dot(P - o));
      }
      out.emplace(id, std::move(track));
    }
    return out;
  }
  std::vector<Eigen::Isometry3d> poses(frames_.size(), Eigen::Isometry3d::Identity());
  for (std::size_t k = first_frame_; k < frames_.size(); ++k) poses[k] = smoothed_pose(k);
  for (const auto& [id, samples] : samples_) {
    BreathingTrack track;
    for (const PointSample& s : samples) {
      if (s.frame < first_frame_) continue;
      const FrameSample& f = frames_[s.frame];
      track.add(f.t, poses[s.frame] * (s.camera_point * (scale / f.scale)));
    }
    if (!track.t.empty()) out.emplace(id, std::move(track));
  }
  return out;
}

void BreathingCompensator::forget_before(double t) {
  while (first_frame_ < frames_.size() && frames_[first_frame_].t < t) ++first_frame_;
  for (auto it = samples_.begin(); it != samples_.end();) {
    auto& v = it->second;
    std::size_t keep = 0;
    while (keep < v.size() && v[keep].frame < first_frame_) ++keep;
    v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(keep));
    it = v.empty() ? samples_.erase(it) : std::next(it);
  }
}

namespace {

// The rigid (or, without fix_scale, similarity) transform A with centre ~ A *
// position over the pairs, by least squares twice: on all pairs, then on those
// within 3 median residuals (points the SLAM has mislocated, or whose fit is
// poor, do not pull it).
Sim3 world_alignment(const std::vector<Eigen::Vector3d>& position, const std::vector<Eigen::Vector3d>& centre,
                     bool fix_scale) {
  Sim3 A = estimate_sim3(centre, position, fix_scale);
  std::vector<double> residual(position.size());
  for (std::size_t i = 0; i < position.size(); ++i) residual[i] = (A * position[i] - centre[i]).norm();
  std::vector<double> sorted = residual;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const double bound = 3.0 * sorted[sorted.size() / 2];
  std::vector<Eigen::Vector3d> p, c;
  for (std::size_t i = 0; i < position.size(); ++i)
    if (residual[i] <= bound) p.push_back(position[i]), c.push_back(centre[i]);
  if (p.size() >= 3) A = estimate_sim3(c, p, fix_scale);
  return A;
}

}  // namespace

std::optional<Sim3> BreathingCompensator::fit(const Map& map, double t, double scale) {
  last_fit_t_ = t;
  pending_t_ = -1.0;
  ++report_.attempts;
  forget_before(t - options_.history_s);
  const auto t0 = std::chrono::steady_clock::now();
  std::map<std::uint64_t, double> spans;
  BreathingModel m;
  const auto span_of = [](const std::vector<double>& times) {
    const auto [lo, hi] = std::minmax_element(times.begin(), times.end());
    return *hi - *lo;
  };
  if (options_.from_rays) {
    std::vector<RayFrame> ray_frames;
    const RayTracks rays = ray_tracks(&ray_frames);
    for (const auto& [id, r] : rays) {
      std::vector<double> times;
      for (const RayObservation& o : r) times.push_back(o.t);
      spans.emplace(id, span_of(times));
    }
    m = fit_breathing_model_from_rays(rays, options_.rays, ray_frames);
  } else {
    const BreathingTracks recorded = tracks(scale);
    for (const auto& [id, track] : recorded) spans.emplace(id, span_of(track.t));
    m = fit_breathing_model(recorded, options_.model);
  }
  report_.fit_ms_total += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  char line[300];
  if (!m.valid) {
    std::snprintf(line, sizeof line, "t = %.2f s: no model (%s)", t, m.reason.c_str());
    report_.log.emplace_back(line);
    return std::nullopt;
  }
  std::vector<Eigen::Vector3d> position, centre;
  std::unordered_map<std::uint64_t, Eigen::Vector3d> in_map;
  for (const MapPointPtr& p : map.points()) in_map.emplace(p->id, p->position);
  for (const BreathingPoint& bp : m.points) {
    if (!bp.breathing) continue;
    const auto it = in_map.find(bp.id);
    if (it == in_map.end()) continue;
    position.push_back(it->second);
    centre.push_back(bp.centre);
  }
  Sim3 A;
  if (position.size() >= 20) A = world_alignment(position, centre, !options_.from_rays);
  report_.world_shift_m = A.t.norm();
  if (report_.first_world_shift_m < 0) report_.first_world_shift_m = report_.world_shift_m;
  std::snprintf(line, sizeof line,
                "t = %.2f s: %.2f breaths/min, %d breathing of %zu points, residual %.2f mm "
                "(static %.2f mm), map moved %.2f mm (scale %.4f) onto the measured poses' world",
                t, m.rate_per_minute(), m.breathing_points, m.points.size(), m.residual_rms_3d * 1000,
                m.static_rms_3d * 1000, report_.world_shift_m * 1000, A.s);
  report_.log.emplace_back(line);
  pending_ = std::move(m);
  pending_spans_ = std::move(spans);
  pending_t_ = t;
  return A;
}

void BreathingCompensator::install(Map& map) {
  if (pending_t_ < 0) throw std::logic_error("BreathingCompensator::install: no fitted model to install");
  const double t = pending_t_;
  pending_t_ = -1.0;
  BreathingModel m = std::move(pending_);
  const std::map<std::uint64_t, double> spans = std::move(pending_spans_);
  pending_spans_.clear();
  std::unordered_map<std::uint64_t, MapPointPtr> by_id;
  for (const MapPointPtr& p : map.points()) by_id.emplace(p->id, p);
  const double omega = 2.0 * M_PI * m.frequency_hz;
  std::vector<MotionField::Sample> field_samples;
  std::vector<std::pair<MapPointPtr, Eigen::Vector3d>> rest;
  std::vector<PointMotionPtr> motions;
  std::set<std::uint64_t> modelled;
  const double period = 1.0 / m.frequency_hz;
  for (const BreathingPoint& bp : m.points) {
    const auto it = by_id.find(bp.id);
    PointMotionPtr motion;
    if (bp.breathing) {
      motion =
          std::make_shared<const PointMotion>(PointMotion::from_sinusoid(omega, bp.direction, bp.amplitude, bp.phase));
    } else {
      // Not periodic: evidence of a static point only when it was seen over a whole cycle; a shorter
      // track says nothing, and the point takes its neighbourhood's motion below.
      const auto span = spans.find(bp.id);
      if (span == spans.end() || span->second < period) continue;
    }
    // A breathing point rests at its fitted centre (where the tissue is on average, from the measured
    // poses); a static one keeps the map's estimate, which the SLAM already has right.
    const Eigen::Vector3d at = bp.breathing || it == by_id.end() ? bp.centre : it->second->position;
    field_samples.push_back({at, motion});
    if (it == by_id.end()) continue;  // culled since it was tracked: only a sample of the field
    rest.emplace_back(it->second, at);
    motions.push_back(motion);
    modelled.insert(bp.id);
  }
  auto field = std::make_shared<const MotionField>(omega, std::move(field_samples), options_.field_neighbours);
  for (const auto& [id, p] : by_id) {
    if (modelled.count(id) > 0) continue;
    PointMotionPtr motion = field->interpolate(p->position);
    // A point without a motion yet (made before the first model) is where its
    // keyframe saw it, displaced; one with a motion already rests at its position.
    Eigen::Vector3d at = p->position;
    if (motion && !p->motion && p->reference) at -= motion->offset(p->reference->timestamp);
    rest.emplace_back(p, at);
    motions.push_back(std::move(motion));
  }
  report_.compensated_points = 0;
  for (const PointMotionPtr& motion : motions)
    if (motion) ++report_.compensated_points;
  map.set_motion(std::move(field), rest, motions);
  model_ = std::move(m);
  ++report_.fits;
  if (report_.first_fit_time_s < 0) report_.first_fit_time_s = t;
}

}  // namespace mspipe::slam
