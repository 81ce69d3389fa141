#include "registration_checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <unordered_map>

namespace mspipe::tasks {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The footprint grid: angular cells of the view from the viewpoint.
// (Shifted as unsigned: left-shifting a negative signed value is undefined in C++17.)
std::int64_t cell_key(std::int64_t iu, std::int64_t iv) {
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(iu) << 32) ^
                                   (static_cast<std::uint64_t>(iv) & 0xffffffffULL));
}

}  // namespace

std::string RegistrationCheckOptions::validate() const {
  if (!(min_fitness >= 0 && min_fitness <= 1)) return "min_fitness must be in [0, 1], got " + num(min_fitness);
  if (!(max_rmse > 0)) return "max_rmse must be > 0 m, got " + num(max_rmse);
  if (!(max_tilt_deg >= 0 && max_tilt_deg <= 180))
    return "max_tilt_deg must be in [0, 180] deg, got " + num(max_tilt_deg);
  if (!(up.allFinite() && up.norm() > 0)) return "up must be a non-zero vector";
  if (!(max_target_distance > 0)) return "max_target_distance must be > 0 m, got " + num(max_target_distance);
  if (!(min_coverage >= 0 && min_coverage <= 1)) return "min_coverage must be in [0, 1], got " + num(min_coverage);
  if (!(coverage_distance > 0 && std::isfinite(coverage_distance)))
    return "coverage_distance must be > 0 m and finite, got " + num(coverage_distance);
  if (!(coverage_cell > 0 && std::isfinite(coverage_cell)))
    return "coverage_cell must be > 0 m and finite, got " + num(coverage_cell);
  if (!(max_disagreement > 0)) return "max_disagreement must be > 0 m, got " + num(max_disagreement);
  if (!(max_scene_motion > 0)) return "max_scene_motion must be > 0 m, got " + num(max_scene_motion);
  if (!(scene_motion_window_s > 0 && std::isfinite(scene_motion_window_s)))
    return "scene_motion_window_s must be > 0 s and finite, got " + num(scene_motion_window_s);
  return {};
}

bool is_length_check(const std::string& name) {
  return name == "rmse" || name == "target_distance" || name == "agreement" || name == "scene_motion";
}

bool RegistrationVerdict::passed() const { return first_failure() == nullptr; }

const RegistrationCheck* RegistrationVerdict::first_failure() const {
  for (const auto& c : checks)
    if (!c.passed) return &c;
  return nullptr;
}

const RegistrationCheck* RegistrationVerdict::find(const std::string& name) const {
  for (const auto& c : checks)
    if (c.name == name) return &c;
  return nullptr;
}

std::string RegistrationVerdict::describe() const {
  std::ostringstream s;
  s.precision(3);
  bool first = true;
  for (const auto& c : checks) {
    if (!c.evaluated) continue;
    if (!first) s << ", ";
    first = false;
    const bool lower_bound = c.name == "fitness" || c.name == "coverage";
    const double k = is_length_check(c.name) ? 1e3 : 1.0;
    const char* unit = is_length_check(c.name) ? " mm" : c.name == "tilt" ? " deg" : "";
    s << c.name << ' ' << c.value * k << unit;
    if (c.passed)
      s << (lower_bound ? " >= " : " <= ") << c.bound * k << " ok";
    else
      s << (lower_bound ? " < " : " > ") << c.bound * k << " FAILED";
  }
  return s.str();
}

double footprint_coverage(const Eigen::Isometry3d& T_world_model, const std::vector<Eigen::Vector3d>& model,
                          const std::vector<Eigen::Vector3d>& map, const Eigen::Vector3d& viewpoint, double cell,
                          double distance) {
  if (model.empty() || map.empty() || !(cell > 0)) return kNaN;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& q : map) centroid += q;
  centroid /= static_cast<double>(map.size());
  const Eigen::Vector3d axis = centroid - viewpoint;
  if (!(axis.norm() > 0)) return kNaN;
  // The view from the viewpoint towards the map: a pinhole camera without image bounds.
  const Eigen::Vector3d z = axis.normalized();
  const Eigen::Vector3d x = z.unitOrthogonal();
  const Eigen::Vector3d y = z.cross(x);
  std::vector<double> depths;
  depths.reserve(map.size());
  for (const auto& q : map) {
    const double d = (q - viewpoint).dot(z);
    if (d > 0) depths.push_back(d);
  }
  if (depths.empty()) return kNaN;
  std::nth_element(depths.begin(), depths.begin() + static_cast<long>(depths.size() / 2), depths.end());
  const double angle = cell / depths[depths.size() / 2];
  // Depth of the front-most point per cell: the map's observed surface and the model's visible one.
  auto fill = [&](const Eigen::Vector3d& p, std::unordered_map<std::int64_t, double>& buffer) {
    const Eigen::Vector3d r = p - viewpoint;
    const double d = r.dot(z);
    if (!(d > 0)) return;
    const auto iu = static_cast<std::int64_t>(std::floor(r.dot(x) / d / angle));
    const auto iv = static_cast<std::int64_t>(std::floor(r.dot(y) / d / angle));
    const auto key = cell_key(iu, iv);
    auto it = buffer.find(key);
    if (it == buffer.end())
      buffer.emplace(key, d);
    else
      it->second = std::min(it->second, d);
  };
  std::unordered_map<std::int64_t, double> observed, visible;
  for (const auto& q : map) fill(q, observed);
  for (const auto& m : model) fill(T_world_model * m, visible);
  std::size_t agree = 0;
  for (const auto& [key, d_map] : observed) {
    const std::int64_t iu = key >> 32;
    const auto iv = static_cast<std::int64_t>(static_cast<std::int32_t>(key & 0xffffffffLL));
    // The model's own cell, else its nearest neighbours (a voxelised model leaves holes at grazing angles).
    double d_model = kNaN;
    if (auto it = visible.find(key); it != visible.end()) {
      d_model = it->second;
    } else {
      double best = std::numeric_limits<double>::infinity();
      for (int du = -1; du <= 1; ++du)
        for (int dv = -1; dv <= 1; ++dv) {
          auto n = visible.find(cell_key(iu + du, iv + dv));
          if (n != visible.end() && std::abs(n->second - d_map) < best) {
            best = std::abs(n->second - d_map);
            d_model = n->second;
          }
        }
    }
    if (!std::isnan(d_model) && std::abs(d_model - d_map) <= distance) ++agree;
  }
  return static_cast<double>(agree) / static_cast<double>(observed.size());
}

RegistrationVerdict check_registration(const RegistrationEvidence& e, const RegistrationCheckOptions& o) {
  RegistrationVerdict v;
  auto add = [&v](const char* name, double value, double bound, bool evaluated, bool passed) {
    v.checks.push_back({name, value, bound, evaluated, evaluated ? passed : true});
  };

  add("fitness", e.fitness, o.min_fitness, true,
      o.min_fitness <= 0 || (!std::isnan(e.fitness) && e.fitness >= o.min_fitness));
  add("rmse", e.rmse, o.max_rmse, !std::isnan(e.rmse), e.rmse <= o.max_rmse);

  const Eigen::Vector3d up = o.up.normalized();
  const double c = std::clamp((e.T_world_model.linear() * up).normalized().dot(up), -1.0, 1.0);
  const double tilt = std::acos(c) * 180.0 / kPi;
  add("tilt", tilt, o.max_tilt_deg, o.max_tilt_deg < 180.0, tilt <= o.max_tilt_deg);

  if (!e.targets.empty() && !e.map.empty()) {
    double worst = 0.0;
    for (const auto& t : e.targets) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& q : e.map) nearest = std::min(nearest, (q - t).squaredNorm());
      worst = std::max(worst, std::sqrt(nearest));
    }
    add("target_distance", worst, o.max_target_distance, true, worst <= o.max_target_distance);
  } else {
    add("target_distance", kNaN, o.max_target_distance, false, true);
  }

  const double coverage = e.viewpoint ? footprint_coverage(e.T_world_model, e.model, e.map, *e.viewpoint,
                                                           o.coverage_cell, o.coverage_distance)
                                      : kNaN;
  add("coverage", coverage, o.min_coverage, !std::isnan(coverage), coverage >= o.min_coverage);

  if (e.global && !e.model.empty()) {
    double sum = 0.0;
    for (const auto& m : e.model) sum += (e.T_world_model * m - *e.global * m).squaredNorm();
    const double rms = std::sqrt(sum / static_cast<double>(e.model.size()));
    add("agreement", rms, o.max_disagreement, true, rms <= o.max_disagreement);
  } else {
    add("agreement", kNaN, o.max_disagreement, false, true);
  }

  const double motion = scene_motion(e.slam_centres, e.measured_centres, o.scene_motion_window_s);
  add("scene_motion", motion, o.max_scene_motion, !std::isnan(motion) && std::isfinite(o.max_scene_motion),
      motion <= o.max_scene_motion);
  return v;
}

double scene_motion(const std::vector<std::pair<double, Eigen::Vector3d>>& slam,
                    const std::vector<std::pair<double, Eigen::Vector3d>>& measured, double window_s) {
  // Pairs by time (both sorted by time; a greedy merge).
  std::vector<std::pair<double, Eigen::Vector3d>> d;  // time, slam - measured
  std::size_t j = 0;
  for (const auto& [t, c] : slam) {
    while (j < measured.size() && measured[j].first < t - 1e-3) ++j;
    if (j < measured.size() && std::abs(measured[j].first - t) <= 1e-3) d.emplace_back(t, c - measured[j].second);
  }
  if (d.size() < 10) return kNaN;
  // Moving average over +-window: the arm's per-frame noise averages out, a periodic or drifting
  // disagreement (the scene moving under a rigid-scene SLAM) stays.
  std::vector<Eigen::Vector3d> smooth(d.size(), Eigen::Vector3d::Zero());
  std::size_t lo = 0, hi = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < d.size(); ++k) {
    while (hi < d.size() && d[hi].first <= d[k].first + window_s) sum += d[hi++].second;
    while (d[lo].first < d[k].first - window_s) sum -= d[lo++].second;
    smooth[k] = sum / static_cast<double>(hi - lo);
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& s : smooth) mean += s;
  mean /= static_cast<double>(smooth.size());
  double ss = 0.0;
  for (const auto& s : smooth) ss += (s - mean).squaredNorm();
  return std::sqrt(ss / static_cast<double>(smooth.size()));
}

}  // namespace mspipe::tasks
