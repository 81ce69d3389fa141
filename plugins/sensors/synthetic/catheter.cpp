#include "catheter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mspipe::synthetic {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kArrive = 0.6;       // s from the point above the grasp point to closing
constexpr double kClose = 0.3;        // s the jaws take to close (and to open on release)
constexpr double kRetract = 1.2;      // s from the opened jaws back to the park position
constexpr double kOpen = 0.35;        // rad per jaw, open
constexpr double kClosed = 0.03;      // rad per jaw, closed on the tube
constexpr double kRingStep = 0.0005;  // m between the tube's rings
constexpr int kSectors = 16;          // around the tube

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

std::string num(double v) {
  std::string s = std::to_string(v);
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

}  // namespace

std::string CatheterOptions::validate() const {
  const SurgeonScript& k = surgeon;
  if (!(radius_m >= 0.0005 && radius_m <= 0.01))
    return "catheter radius_m = " + num(radius_m) + " must lie in [0.0005, 0.01] m";
  if (!(length_m > 0.01 && length_m <= 0.2))
    return "catheter length_m = " + num(length_m) + " must lie in (0.01, 0.2] m";
  if (marker_bands < 2) return "catheter marker_bands = " + std::to_string(marker_bands) + " must be >= 2";
  if (!(marker_length_m > 0)) return "catheter marker_length_m = " + num(marker_length_m) + " must be > 0";
  if (!(marker_centre_m - 0.5 * marker_length_m >= 0.006))
    return "catheter marker_centre_m = " + num(marker_centre_m) +
           " must leave 6 mm to the anchor: >= " + num(0.006 + 0.5 * marker_length_m);
  if (!(grasp_at_m >= marker_centre_m + 0.5 * marker_length_m && grasp_at_m <= length_m))
    return "catheter grasp_at_m = " + num(grasp_at_m) + " must lie beyond the marker and on the tube: [" +
           num(marker_centre_m + 0.5 * marker_length_m) + ", " + num(length_m) + "] m";
  if (!std::isfinite(heading_deg)) return "catheter heading_deg must be finite";
  if (k.occlude_s >= 0 && !(k.occlude_duration_s > 0))
    return "surgeon occlude_duration_s = " + num(k.occlude_duration_s) + " must be > 0";
  const double free_from = k.occlude_s >= 0 ? k.occlude_s + kArrive + k.occlude_duration_s : 0.0;
  if (!(k.approach_s >= free_from))
    return "surgeon approach_s = " + num(k.approach_s) + " must be >= " + num(free_from) +
           (k.occlude_s >= 0 ? " (after the hover over the marker)" : "");
  if (!(k.grasp_s - kArrive > k.approach_s))
    return "surgeon grasp_s = " + num(k.grasp_s) + " must be > approach_s + " + num(kArrive) + " = " +
           num(k.approach_s + kArrive);
  if (!(k.lift_s >= k.grasp_s)) return "surgeon lift_s = " + num(k.lift_s) + " must be >= grasp_s = " + num(k.grasp_s);
  if (!(k.lift_duration_s > 0)) return "surgeon lift_duration_s = " + num(k.lift_duration_s) + " must be > 0";
  if (!(k.lift_m >= 0 && k.lift_m <= 0.1)) return "surgeon lift_m = " + num(k.lift_m) + " must lie in [0, 0.1] m";
  if (k.release_s >= 0 && !(k.release_s >= k.lift_s + k.lift_duration_s))
    return "surgeon release_s = " + num(k.release_s) +
           " must be < 0 (never) or >= lift_s + lift_duration_s = " + num(k.lift_s + k.lift_duration_s);
  if (!(k.fall_s > 0)) return "surgeon fall_s = " + num(k.fall_s) + " must be > 0";
  if (!k.trocar.allFinite() || !k.park_offset.allFinite() || !k.occlude_offset.allFinite())
    return "surgeon trocar, park_offset and occlude_offset must be finite";
  return {};
}

Catheter::Catheter(const CatheterOptions& options, const Scene& scene) : options_(options), scene_(&scene) {
  if (auto problem = options_.validate(); !problem.empty()) throw std::invalid_argument(problem);
  heading_ = Eigen::Vector2d(std::cos(options_.heading_deg * kDeg), std::sin(options_.heading_deg * kDeg));
  grasp_rest_ = rest(options_.grasp_at_m);
  marker_rest_ = rest(options_.marker_centre_m);
  const SurgeonScript& k = options_.surgeon;
  keys_.push_back({0.0, k.park_offset});
  if (k.occlude_s >= 0) {
    const Eigen::Vector3d hover = marker_rest_ + k.occlude_offset - grasp_rest_;
    keys_.push_back({k.occlude_s, k.park_offset});
    keys_.push_back({k.occlude_s + kArrive, hover});
    keys_.push_back({k.occlude_s + kArrive + k.occlude_duration_s, hover});
  }
  keys_.push_back({k.approach_s, keys_.back().offset});
  keys_.push_back({k.grasp_s - kArrive, Eigen::Vector3d(0, 0, 0.010)});
  keys_.push_back({k.grasp_s - kClose, Eigen::Vector3d::Zero()});
  keys_.push_back({k.lift_s, Eigen::Vector3d::Zero()});
  keys_.push_back({k.lift_s + k.lift_duration_s, Eigen::Vector3d(0, 0, k.lift_m)});
  if (k.release_s >= 0) {
    const Eigen::Vector3d at = script_offset(k.release_s);
    keys_.push_back({k.release_s, at});
    keys_.push_back({k.release_s + kClose, at});
    keys_.push_back({k.release_s + kClose + kRetract, k.park_offset});
  }
}

Eigen::Vector3d Catheter::rest(double s) const {
  s = std::clamp(s, 0.0, options_.length_m);
  const Eigen::Vector2d p = options_.anchor + s * heading_;
  const double r = options_.radius_m;
  // Lying on the tissue (0.2 mm clear of it); the first 6 mm emerge from under the surface.
  const double z = scene_->height(p.x(), p.y()) + r * (2.0 * smoothstep(0.0, 0.006, s) - 1.0) + 0.0002;
  return {p.x(), p.y(), z};
}

Eigen::Vector3d Catheter::script_offset(double t) const {
  if (t <= keys_.front().t) return keys_.front().offset;
  for (std::size_t i = 0; i + 1 < keys_.size(); ++i) {
    const Key &a = keys_[i], &b = keys_[i + 1];
    if (t < b.t) return a.offset + smoothstep(a.t, b.t, t) * (b.offset - a.offset);
  }
  return keys_.back().offset;
}

bool Catheter::held(double t) const {
  const SurgeonScript& k = options_.surgeon;
  return t >= k.grasp_s && (k.release_s < 0 || t < k.release_s);
}

Eigen::Vector3d Catheter::displacement(double t) const {
  const SurgeonScript& k = options_.surgeon;
  if (t < k.grasp_s) return Eigen::Vector3d::Zero();
  if (held(t)) return script_offset(t);
  // Released: a fall from rest back to the rest shape.
  const double u = std::clamp((t - k.release_s) / k.fall_s, 0.0, 1.0);
  return (1.0 - u * u) * script_offset(k.release_s);
}

Eigen::Vector3d Catheter::centre(double s, double t, const Eigen::Vector3d& breathing) const {
  const Eigen::Vector3d p0 = rest(s);
  const double w = smoothstep(0.0, options_.grasp_at_m, s);
  return p0 + scene_->breathing_weight(p0.x(), p0.y()) * breathing + w * displacement(t);
}

Eigen::Vector3d Catheter::tangent(double s, double t, const Eigen::Vector3d& breathing) const {
  const double h = 0.5 * kRingStep;
  const double a = std::max(0.0, s - h), b = std::min(options_.length_m, s + h);
  return (centre(b, t, breathing) - centre(a, t, breathing)).normalized();
}

Eigen::Vector3d Catheter::surgeon_tip(double t, const Eigen::Vector3d& breathing) const {
  return grasp_rest_ + scene_->breathing_weight(grasp_rest_.x(), grasp_rest_.y()) * breathing + script_offset(t);
}

double Catheter::jaw_opening(double t) const {
  const SurgeonScript& k = options_.surgeon;
  double closing = smoothstep(k.grasp_s - kClose, k.grasp_s, t);
  if (k.release_s >= 0) closing *= 1.0 - smoothstep(k.release_s, k.release_s + kClose, t);
  return kOpen + closing * (kClosed - kOpen);
}

CatheterTruth Catheter::truth(double t, const Eigen::Vector3d& breathing) const {
  CatheterTruth g;
  const double sm = options_.marker_centre_m;
  const Eigen::Vector3d p = centre(sm, t, breathing);
  const Eigen::Vector3d x = tangent(sm, t, breathing);
  const Eigen::Vector3d z = (Eigen::Vector3d::UnitZ() - x.z() * x).normalized();
  g.T_world_marker.linear().col(0) = x;
  g.T_world_marker.linear().col(1) = z.cross(x);
  g.T_world_marker.linear().col(2) = z;
  g.T_world_marker.translation() = p;
  // The scripted motion's velocity (the breathing's is left out).
  const double h = 1e-3;
  g.marker_velocity = (centre(sm, t + h, breathing) - centre(sm, t - h, breathing)) / (2 * h);
  g.grasp_point = centre(options_.grasp_at_m, t, breathing);
  g.lift = (p - centre(sm, -1.0, breathing)).z();
  const Eigen::Vector3d tip = surgeon_tip(t, breathing);
  const Eigen::Vector3d d = (tip - options_.surgeon.trocar).normalized();
  const Eigen::Vector3d ref = std::abs(d.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d e1 = d.cross(ref).normalized();
  g.T_world_surgeon_tip.linear().col(0) = e1;
  g.T_world_surgeon_tip.linear().col(1) = d.cross(e1);
  g.T_world_surgeon_tip.linear().col(2) = d;
  g.T_world_surgeon_tip.translation() = tip;
  g.jaw_opening = jaw_opening(t);
  g.held = held(t);
  return g;
}

void Catheter::build(double t, const Eigen::Vector3d& breathing, Geometry& out,
                     std::vector<Eigen::Vector2f>& surface) const {
  const double length = options_.length_m, r = options_.radius_m;
  const int rings = static_cast<int>(std::ceil(length / kRingStep));
  const int base = static_cast<int>(out.vertices.size());
  const int per_ring = kSectors + 1;  // the seam is duplicated so that the angle interpolates within a triangle
  Eigen::Vector3d last_tangent = Eigen::Vector3d::UnitX();
  for (int i = 0; i <= rings; ++i) {
    const double s = length * i / rings;
    const Eigen::Vector3d c = centre(s, t, breathing);
    const Eigen::Vector3d tan = tangent(s, t, breathing);
    Eigen::Vector3d e1 = tan.cross(Eigen::Vector3d::UnitZ());
    e1 = e1.norm() > 1e-6 ? e1.normalized() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d e2 = e1.cross(tan);  // up at rest
    for (int j = 0; j <= kSectors; ++j) {
      const double a = 2.0 * M_PI * j / kSectors;
      const Eigen::Vector3d n = std::cos(a) * e1 + std::sin(a) * e2;
      out.vertices.push_back((c + r * n).cast<float>());
      out.normals.push_back(n.cast<float>());
      out.material.push_back(Geometry::kCatheter);
      surface.emplace_back(static_cast<float>(s), static_cast<float>(a));
    }
    last_tangent = tan;
  }
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < kSectors; ++j) {
      const int a = base + i * per_ring + j, b = a + 1;
      out.triangles.emplace_back(a, b, b + per_ring);
      out.triangles.emplace_back(a, b + per_ring, a + per_ring);
    }
  }
  // A flat cap on the free end.
  const Eigen::Vector3d end = centre(length, t, breathing);
  const int cap = static_cast<int>(out.vertices.size());
  out.vertices.push_back(end.cast<float>());
  out.normals.push_back(last_tangent.cast<float>());
  out.material.push_back(Geometry::kCatheter);
  surface.emplace_back(static_cast<float>(length), 0.0f);
  const int last = base + rings * per_ring;
  for (int j = 0; j < kSectors; ++j) out.triangles.emplace_back(cap, last + j, last + j + 1);

  add_instrument(out, options_.surgeon.trocar, surgeon_tip(t, breathing), jaw_opening(t));
}

Eigen::Vector3f Catheter::albedo(float s, float angle) const {
  const double from = options_.marker_centre_m - 0.5 * options_.marker_length_m;
  const double u = (s - from) / options_.marker_length_m;
  if (u < 0.0 || u >= 1.0) return {150.0f, 195.0f, 222.0f};  // plain silicone, BGR
  const int band = std::min(options_.marker_bands - 1, static_cast<int>(u * options_.marker_bands));
  const int sector = static_cast<int>(std::floor(angle / (0.5 * M_PI)));
  const bool dark = ((band + sector) % 2 + 2) % 2 == 1;
  return dark ? Eigen::Vector3f(50.0f, 38.0f, 48.0f) : Eigen::Vector3f(238.0f, 240.0f, 236.0f);
}

}  // namespace mspipe::synthetic
