#include "breathing/ray_breathing_fit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Dense>

namespace mspipe::slam {

namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

/// A point's rays in the world: origins, unit directions, times from t_ref.
struct PointRays {
  std::uint64_t id = 0;
  std::vector<const RayObservation*> observations;  // those kept (see step 1)
  std::vector<Eigen::Vector3d> origin, direction;
  std::vector<double> tau;
  double span = 0.0;
  Eigen::Vector3d rest = Eigen::Vector3d::Zero();  // the static triangulation
  double ss_static = 0.0;                          // its squared perpendicular distances
  double weight = 1.0;                             // 1 / (depth sigma)^2: distances in observation sigmas
  double depth = 0.0;                              // mean distance from the cameras
};

Eigen::Vector3d perpendicular(const Eigen::Vector3d& r, const Eigen::Vector3d& d) { return d - r * r.dot(d); }

/// The sums over a point's rays, at one frequency w, that the least squares
/// of its motion m + v sin(w tau + phi) on the rays' perpendicular distances
/// needs at any phase phi: with P_j the projector across ray j, o_j its
/// origin, s_j = sin(w tau_j), c_j = cos(w tau_j), the sums of P_j, s P, c P,
/// s^2 P, s c P, c^2 P, P o, s P o, c P o and o^T P o.
struct RaySums {
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero(), sP = Eigen::Matrix3d::Zero(), cP = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d ssP = Eigen::Matrix3d::Zero(), scP = Eigen::Matrix3d::Zero(), ccP = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Po = Eigen::Vector3d::Zero(), sPo = Eigen::Vector3d::Zero(), cPo = Eigen::Vector3d::Zero();
  double oPo = 0.0;
};

RaySums ray_sums(const PointRays& p, double omega) {
  RaySums S;
  for (std::size_t j = 0; j < p.tau.size(); ++j) {
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - p.direction[j] * p.direction[j].transpose();
    const double s = std::sin(omega * p.tau[j]), c = std::cos(omega * p.tau[j]);
    const Eigen::Vector3d Po = P * p.origin[j];
    S.P += P;
    S.sP += s * P;
    S.cP += c * P;
    S.ssP += s * s * P;
    S.scP += s * c * P;
    S.ccP += c * c * P;
    S.Po += Po;
    S.sPo += s * Po;
    S.cPo += c * Po;
    S.oPo += p.origin[j].dot(Po);
  }
  return S;
}

/// The point's least-squares m and v at phase phi (6 unknowns, linear), and
/// what is left of its squared perpendicular distances.
struct PhaseFit {
  Eigen::Vector3d m, v;
  double ss = 0.0;
};

PhaseFit fit_at_phase(const RaySums& S, double phi) {
  const double cp = std::cos(phi), sp = std::sin(phi);
  Eigen::Matrix<double, 6, 6> N;
  const Eigen::Matrix3d gP = cp * S.sP + sp * S.cP;
  N.block<3, 3>(0, 0) = S.P;
  N.block<3, 3>(0, 3) = gP;
  N.block<3, 3>(3, 0) = gP;
  N.block<3, 3>(3, 3) = cp * cp * S.ssP + 2 * sp * cp * S.scP + sp * sp * S.ccP;
  // The motion along a ray is seen only through the other rays' directions:
  // a whisper of damping keeps an unseen component at zero, not at infinity.
  const double damping = 1e-9 * N.trace() / 6.0;
  for (int k = 3; k < 6; ++k) N(k, k) += damping;
  Eigen::Matrix<double, 6, 1> r;
  r << S.Po, cp * S.sPo + sp * S.cPo;
  const Eigen::Matrix<double, 6, 1> x = N.ldlt().solve(r);
  PhaseFit f;
  f.m = x.head<3>();
  f.v = x.tail<3>();
  f.ss = std::max(0.0, S.oPo - x.dot(r));  // the minimum of x^T N x - 2 x^T r + sum o^T P o
  return f;
}

/// The camera-frame point of a pose corrected by delta (rotation vector, then
/// translation; T = T_obs * Delta) from its position X_obs in the uncorrected camera.
template <typename T>
Eigen::Matrix<T, 3, 1> corrected(const Eigen::Matrix<T, 3, 1>& X_obs, const T* delta) {
  const T minus_r[3] = {-delta[0], -delta[1], -delta[2]};
  const T shifted[3] = {X_obs[0] - delta[3], X_obs[1] - delta[4], X_obs[2] - delta[5]};
  Eigen::Matrix<T, 3, 1> X;
  ceres::AngleAxisRotatePoint(minus_r, shifted, X.data());
  return X;
}

/// A ray from a pose corrected by delta (zero and constant for an exact pose).
struct BreathingRayFrameCost {
  BreathingRayFrameCost(const RayObservation& o, double time)
      : R_cw(o.T_world_camera.linear().transpose()),
        centre(o.T_world_camera.translation()),
        xn(o.xn),
        inv_sigma(1.0 / o.sigma),
        tau(time) {}
  template <typename T>
  bool operator()(const T* omega, const T* phi, const T* mv, const T* delta, T* residual) const {
    const T s = ceres::sin(omega[0] * tau + phi[0]);
    Eigen::Matrix<T, 3, 1> P;
    for (int k = 0; k < 3; ++k) P[k] = mv[k] + mv[3 + k] * s - centre[k];
    const Eigen::Matrix<T, 3, 1> X = corrected<T>(R_cw.cast<T>() * P, delta);
    if (X[2] <= T(1e-9)) return false;
    residual[0] = (X[0] / X[2] - xn[0]) * inv_sigma;
    residual[1] = (X[1] / X[2] - xn[1]) * inv_sigma;
    return true;
  }
  Eigen::Matrix3d R_cw;
  Eigen::Vector3d centre;
  Eigen::Vector2d xn;
  double inv_sigma, tau;
};

/// A frame's correction against its measured pose: (delta - delta_measured) / sigma.
struct FramePriorCost {
  FramePriorCost(const Eigen::Matrix<double, 6, 1>& measured, double rotation_sigma, double translation_sigma)
      : at(measured), inv_r(1.0 / rotation_sigma), inv_t(1.0 / translation_sigma) {}
  template <typename T>
  bool operator()(const T* delta, T* residual) const {
    for (int k = 0; k < 3; ++k) residual[k] = (delta[k] - at[k]) * inv_r;
    for (int k = 3; k < 6; ++k) residual[k] = (delta[k] - at[k]) * inv_t;
    return true;
  }
  Eigen::Matrix<double, 6, 1> at;
  double inv_r, inv_t;
};

}  // namespace

std::string RayBreathingFitOptions::validate() const {
  if (!(min_frequency_hz > 0)) return "min_frequency_hz = " + num(min_frequency_hz) + " must be > 0";
  if (!(max_frequency_hz > min_frequency_hz))
    return "max_frequency_hz = " + num(max_frequency_hz) + " must be above min_frequency_hz = " + num(min_frequency_hz);
  if (!(frequency_margin > 0 && frequency_margin <= 1))
    return "frequency_margin = " + num(frequency_margin) + " is outside (0, 1]";
  if (min_observations < 10)
    return "min_observations = " + std::to_string(min_observations) + " is below the minimum 10";
  if (!(min_ray_spread_deg > 0)) return "min_ray_spread_deg = " + num(min_ray_spread_deg) + " must be > 0";
  if (!(min_cycles > 0)) return "min_cycles = " + num(min_cycles) + " must be > 0";
  if (!(min_explained >= 0 && min_explained < 1)) return "min_explained = " + num(min_explained) + " is outside [0, 1)";
  if (!(min_f_statistic >= 0)) return "min_f_statistic = " + num(min_f_statistic) + " is below the minimum 0";
  if (!(min_amplitude >= 0)) return "min_amplitude = " + num(min_amplitude) + " is below the minimum 0";
  if (!(common_motion_sigmas >= 0))
    return "common_motion_sigmas = " + num(common_motion_sigmas) + " is below the minimum 0";
  if (!(huber_sigmas >= 0)) return "huber_sigmas = " + num(huber_sigmas) + " is below the minimum 0";
  if (max_iterations < 1) return "max_iterations = " + std::to_string(max_iterations) + " is below the minimum 1";
  return {};
}

BreathingModel fit_breathing_model_from_rays(const RayTracks& tracks, const RayBreathingFitOptions& options,
                                             const std::vector<RayFrame>& frames) {
  if (std::string e = options.validate(); !e.empty()) throw std::invalid_argument("ray breathing fit: " + e);
  for (std::size_t k = 0; k < frames.size(); ++k)
    if (!(frames[k].translation_sigma > 0) || !(frames[k].rotation_sigma_rad > 0) ||
        !frames[k].T_world_camera_measured.matrix().allFinite())
      throw std::invalid_argument("ray breathing fit: frame " + std::to_string(k) + ": translation_sigma " +
                                  num(frames[k].translation_sigma) + ", rotation_sigma_rad " +
                                  num(frames[k].rotation_sigma_rad) + " must be > 0 and the pose finite");
  BreathingModel model;
  double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo;
  for (const auto& [id, obs] : tracks) {
    for (std::size_t j = 0; j < obs.size(); ++j) {
      const RayObservation& o = obs[j];
      if (!(o.sigma > 0) || !std::isfinite(o.sigma) || !o.T_world_camera.matrix().allFinite() || !o.xn.allFinite() ||
          !std::isfinite(o.t))
        throw std::invalid_argument("ray breathing fit: point " + std::to_string(id) + ", observation " +
                                    std::to_string(j) + ": sigma " + num(o.sigma) +
                                    ", time, pose and image coordinates must be finite and sigma > 0");
      if (o.frame < -1 || o.frame >= static_cast<int>(frames.size()))
        throw std::invalid_argument("ray breathing fit: point " + std::to_string(id) + ", observation " +
                                    std::to_string(j) + ": frame " + std::to_string(o.frame) + " is not one of the " +
                                    std::to_string(frames.size()) + " frames given (-1: an exact pose)");
    }
    if (static_cast<int>(obs.size()) < options.min_observations) continue;
    for (const RayObservation& o : obs) {
      t_lo = std::min(t_lo, o.t);
      t_hi = std::max(t_hi, o.t);
    }
  }
  if (!(t_hi >= t_lo)) {
    model.reason = "no point has at least " + std::to_string(options.min_observations) + " observations";
    return model;
  }
  const double t_ref = 0.5 * (t_lo + t_hi);  // decorrelates frequency and phase

  // 1. Rays and static positions.
  std::vector<PointRays> points;
  const double min_cos_spread = std::cos(options.min_ray_spread_deg * M_PI / 180.0);
  double longest = 0.0;
  for (const auto& [id, obs] : tracks) {
    if (static_cast<int>(obs.size()) < options.min_observations) continue;
    PointRays p;
    p.id = id;
    std::vector<Eigen::Vector3d> origin, direction;
    for (const RayObservation& o : obs) {
      origin.push_back(o.T_world_camera.translation());
      direction.push_back((o.T_world_camera.linear() * Eigen::Vector3d(o.xn.x(), o.xn.y(), 1.0)).normalized());
    }
    // The static triangulation over the kept rays, twice: a SLAM's tracks hold
    // a few wrong associations, rays centimetres from the point or behind it,
    // which would dominate the least squares (and put the point behind a
    // camera, where its projection is undefined). After the first pass a ray
    // is dropped when the point is behind its camera or the ray passes
    // farther than five times the median distance (a sinusoid's largest
    // distance is about 1.4 times its median) and three sigmas.
    std::vector<bool> keep(obs.size(), true);
    Eigen::Vector3d rest = Eigen::Vector3d::Zero();
    bool placed = false;
    for (int pass = 0; pass < 2; ++pass) {
      Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
      Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
      int n = 0;
      for (std::size_t j = 0; j < obs.size(); ++j) {
        if (!keep[j]) continue;
        const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - direction[j] * direction[j].transpose();
        A += P;
        rhs += P * origin[j];
        ++n;
      }
      if (n < options.min_observations) break;
      rest = A.ldlt().solve(rhs);
      if (!rest.allFinite()) break;
      placed = true;
      if (pass == 1) break;
      std::vector<double> distance(obs.size(), 0.0), kept_distances;
      for (std::size_t j = 0; j < obs.size(); ++j) {
        distance[j] = perpendicular(direction[j], rest - origin[j]).norm();
        kept_distances.push_back(distance[j]);
      }
      std::nth_element(kept_distances.begin(), kept_distances.begin() + static_cast<std::ptrdiff_t>(obs.size() / 2),
                       kept_distances.end());
      const double median = kept_distances[obs.size() / 2];
      for (std::size_t j = 0; j < obs.size(); ++j) {
        const double depth = direction[j].dot(rest - origin[j]);
        const double floor = 3.0 * obs[j].sigma * std::abs(depth);
        keep[j] = depth > 0 && distance[j] <= std::max(5.0 * median, floor);
      }
    }
    if (!placed) continue;
    p.rest = rest;
    Eigen::Vector3d mean_direction = Eigen::Vector3d::Zero();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, sigma = 0.0, depth = 0.0;
    bool behind = false;
    for (std::size_t j = 0; j < obs.size(); ++j) {
      if (!keep[j]) continue;
      const RayObservation& o = obs[j];
      p.observations.push_back(&o);
      p.origin.push_back(origin[j]);
      p.direction.push_back(direction[j]);
      mean_direction += direction[j];
      p.tau.push_back(o.t - t_ref);
      lo = std::min(lo, o.t);
      hi = std::max(hi, o.t);
      sigma += o.sigma;
      const double d = direction[j].dot(rest - origin[j]);
      behind = behind || !(d > 0);
      depth += d;
      p.ss_static += perpendicular(direction[j], rest - origin[j]).squaredNorm();
    }
    if (static_cast<int>(p.observations.size()) < options.min_observations || behind) continue;
    mean_direction.normalize();
    double min_cos = 1.0;
    for (const Eigen::Vector3d& r : p.direction) min_cos = std::min(min_cos, r.dot(mean_direction));
    if (min_cos > min_cos_spread) continue;  // rays too parallel to place the point in depth
    depth /= static_cast<double>(p.observations.size());
    sigma /= static_cast<double>(p.observations.size());
    p.weight = 1.0 / (depth * depth * sigma * sigma);
    p.depth = depth;
    p.span = hi - lo;
    longest = std::max(longest, p.span);
    points.push_back(std::move(p));
  }
  auto static_point = [](const PointRays& p) {
    BreathingPoint b;
    b.id = p.id;
    b.centre = p.rest;
    b.samples = static_cast<int>(p.tau.size());
    b.rms = std::sqrt(p.ss_static / static_cast<double>(p.tau.size()));
    return b;
  };
  if (points.empty() || longest <= 0) {
    model.reason = points.empty() ? "no point has rays spread by " + num(options.min_ray_spread_deg) + " deg"
                                  : "the observations span no time";
    for (const PointRays& p : points) model.points.push_back(static_point(p));
    return model;
  }

  // 2. The periodogram of rays: the summed reduction (in sigmas squared) of
  // the perpendicular distances by a sinusoid of frequency f and phase phi
  // shared by every point (eq. 7.1: the breathing's rate and phase are the
  // patient's, each point has its own direction and amplitude), on a grid of f
  // ten times finer than the resolution 1/T and of phi in 15 deg steps (phi
  // and phi + pi are the same fit, v changing sign), the peak refined by
  // parabolas. Why the phase is shared: a point's own phase lets a sinusoid of
  // any low frequency follow whatever slow error its track has (a corner
  // detected a little differently as the view turns, a track of less than a
  // cycle); such errors differ from point to point and do not add up at one
  // phase, the breathing does.
  const double df = std::min(1.0 / (10.0 * longest), (options.max_frequency_hz - options.min_frequency_hz) / 20.0);
  constexpr int kPhases = 12;
  const double dphi = M_PI / kPhases;
  std::vector<double> grid;
  std::vector<std::array<double, kPhases>> power;
  std::vector<RaySums> sums(points.size());
  const auto power_at = [&](const std::vector<RaySums>& at, double phi) {
    double total = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i)
      total += points[i].weight * std::max(0.0, points[i].ss_static - fit_at_phase(at[i], phi).ss);
    return total;
  };
  for (double f = options.min_frequency_hz; f <= options.max_frequency_hz + 1e-12; f += df) {
    for (std::size_t i = 0; i < points.size(); ++i) sums[i] = ray_sums(points[i], 2 * M_PI * f);
    std::array<double, kPhases> row{};
    for (int k = 0; k < kPhases; ++k) row[static_cast<std::size_t>(k)] = power_at(sums, k * dphi);
    grid.push_back(f);
    power.push_back(row);
  }
  std::size_t peak_f = 0, peak_phi = 0;
  for (std::size_t i = 0; i < grid.size(); ++i)
    for (std::size_t k = 0; k < static_cast<std::size_t>(kPhases); ++k)
      if (power[i][k] > power[peak_f][peak_phi]) peak_f = i, peak_phi = k;
  const auto vertex = [](double a, double b, double c) {  // offset of a parabola's top, in steps
    const double denom = a - 2 * b + c;
    return denom < 0 ? 0.5 * (a - c) / denom : 0.0;
  };
  double f0 = grid[peak_f];
  if (peak_f > 0 && peak_f + 1 < grid.size())
    f0 += df * vertex(power[peak_f - 1][peak_phi], power[peak_f][peak_phi], power[peak_f + 1][peak_phi]);
  const std::size_t before = (peak_phi + kPhases - 1) % kPhases, after = (peak_phi + 1) % kPhases;
  // Across the wrap phi + pi = phi, so the neighbours are those of the circle of length pi.
  double phi0 = peak_phi * dphi + dphi * vertex(power[peak_f][before], power[peak_f][peak_phi], power[peak_f][after]);
  model.periodogram_peak_hz = f0;
  // A peak on the band's edge is the slope of something outside it (an arm's
  // slowly drifting bias looks like a slow common motion of every point):
  // not a breathing in the band.
  if (peak_f == 0 || peak_f + 1 == grid.size()) {
    model.reason = "the periodogram of rays peaks at the band's edge (" + num(grid[peak_f]) + " Hz of [" +
                   num(options.min_frequency_hz) + ", " + num(options.max_frequency_hz) +
                   "] Hz): no breathing in the band";
    for (const PointRays& p : points) model.points.push_back(static_point(p));
    return model;
  }

  // 3. Starts at the peak: each point's m and v at (f0, phi0), and which
  // points clearly breathe (the same test as after the joint fit, below).
  // Every point enters the joint fit with a motion (zero for those that do
  // not yet pass): a moving point held static would pull the frames' poses
  // along with it, and the poses the breathing of every other point.
  const auto is_breathing = [&](double ss_static, double ss, std::size_t n, double amplitude, double span, double f) {
    const double explained = ss_static > 0 ? std::max(0.0, 1.0 - ss / ss_static) : 0.0;
    // F statistic of the motion's three parameters against what the fit
    // leaves (two degrees of freedom per ray: the perpendicular distance).
    const double dof = std::max(1.0, 2.0 * static_cast<double>(n) - 6.0);
    const double f_statistic = ss > 0 ? ((ss_static - ss) / 3.0) / (ss / dof) : 0.0;
    return f_statistic >= options.min_f_statistic && explained >= options.min_explained &&
           amplitude >= options.min_amplitude && amplitude > 0 && span * f >= options.min_cycles;
  };
  struct Start {
    std::size_t point;
    double mv[6];  // m, then v
  };
  std::vector<Start> starts;
  double best_explained = 0.0;
  int breathing_at_start = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const PointRays& p = points[i];
    const PhaseFit fit = fit_at_phase(ray_sums(p, 2 * M_PI * f0), phi0);
    best_explained = std::max(best_explained, p.ss_static > 0 ? std::max(0.0, 1.0 - fit.ss / p.ss_static) : 0.0);
    bool breathing = is_breathing(p.ss_static, fit.ss, p.tau.size(), fit.v.norm(), p.span, f0);
    // The start must be in front of every camera (the projection is undefined behind it): a
    // fit driven by few rays can swing through a camera; such a point starts static.
    for (std::size_t j = 0; j < p.tau.size() && breathing; ++j) {
      const Eigen::Vector3d X = fit.m + fit.v * std::sin(2 * M_PI * f0 * p.tau[j] + phi0);
      breathing = p.direction[j].dot(X - p.origin[j]) > 0;
    }
    breathing_at_start += breathing;
    const Eigen::Vector3d m = breathing ? fit.m : p.rest, v = breathing ? fit.v : Eigen::Vector3d::Zero();
    starts.push_back({i, {m.x(), m.y(), m.z(), v.x(), v.y(), v.z()}});
    model.points.push_back(static_point(p));
  }
  if (breathing_at_start == 0) {
    model.reason = "no point moves periodically in [" + num(options.min_frequency_hz) + ", " +
                   num(options.max_frequency_hz) + "] Hz: the best removes " + num(best_explained) +
                   " of its static residual at the periodogram peak " + num(f0) + " Hz (needs " +
                   num(options.min_explained) + ")";
    return model;
  }

  // 4. The joint fit on the image residuals.
  double omega = 2 * M_PI * f0, phi = phi0;
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::HuberLoss huber(options.huber_sigmas > 0 ? options.huber_sigmas : 1.0);
  ceres::LossFunction* loss = options.huber_sigmas > 0 ? &huber : nullptr;
  // Each used frame's correction, starting at zero (the observations' poses), its prior at the measured pose.
  std::vector<std::array<double, 6>> delta(frames.size(), std::array<double, 6>{});
  std::vector<bool> frame_used(frames.size(), false);
  const auto frame_block = [&](const RayObservation& o) -> double* {
    const auto k = static_cast<std::size_t>(o.frame);
    if (!frame_used[k]) {
      frame_used[k] = true;
      const Eigen::Isometry3d D = o.T_world_camera.inverse() * frames[k].T_world_camera_measured;
      const Eigen::AngleAxisd aa(D.linear());
      Eigen::Matrix<double, 6, 1> at;
      at << aa.angle() * aa.axis(), D.translation();
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FramePriorCost, 6, 6>(
                                   new FramePriorCost(at, frames[k].rotation_sigma_rad, frames[k].translation_sigma)),
                               nullptr, delta[k].data());
    }
    return delta[k].data();
  };
  // Observations with an exact pose (frame -1) share a correction held at zero.
  std::array<double, 6> exact{};
  for (Start& s : starts) {
    const PointRays& p = points[s.point];
    for (std::size_t j = 0; j < p.tau.size(); ++j) {
      const RayObservation& o = *p.observations[j];
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<BreathingRayFrameCost, 2, 1, 1, 6, 6>(new BreathingRayFrameCost(o, p.tau[j])),
          loss, &omega, &phi, s.mv, o.frame >= 0 ? frame_block(o) : exact.data());
    }
  }
  {
    const double f_lo = std::max(options.min_frequency_hz, f0 * (1.0 - options.frequency_margin));
    const double f_hi = std::min(options.max_frequency_hz, f0 * (1.0 + options.frequency_margin));
    problem.SetParameterLowerBound(&omega, 0, 2 * M_PI * std::min(f_lo, f0));
    problem.SetParameterUpperBound(&omega, 0, 2 * M_PI * std::max(f_hi, f0));
  }
  ceres::Solver::Options solver;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // The per-point blocks are eliminated around the shared w, phi and the frames' corrections.
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (Start& s : starts) ordering->AddElementToGroup(s.mv, 0);
  ordering->AddElementToGroup(&omega, 1);
  ordering->AddElementToGroup(&phi, 1);
  if (problem.HasParameterBlock(exact.data())) problem.SetParameterBlockConstant(exact.data());
  int used_frames = 0;
  for (std::size_t k = 0; k < frames.size(); ++k)
    if (frame_used[k]) ordering->AddElementToGroup(delta[k].data(), 1), ++used_frames;
  const bool sparse = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE);
  solver.linear_solver_ordering = ordering;
  solver.linear_solver_type = used_frames > 100 && sparse ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
  if (solver.linear_solver_type == ceres::SPARSE_SCHUR)
    solver.sparse_linear_algebra_library_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                                                    ? ceres::SUITE_SPARSE
                                                    : ceres::EIGEN_SPARSE;
  solver.max_num_iterations = options.max_iterations;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  model.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable() || !std::isfinite(omega) || !std::isfinite(phi)) {
    model.reason = "the Levenberg-Marquardt fit failed: " + summary.message;
    model.points.clear();
    return model;
  }

  // The joint fit ran onto the band's edge: as a peak there (above), not a breathing in the band.
  const double fitted_hz = omega / (2 * M_PI);
  if (fitted_hz <= options.min_frequency_hz * 1.001 || fitted_hz >= options.max_frequency_hz * 0.999) {
    model.reason = "the joint fit's frequency ran onto the band's edge (" + num(fitted_hz) + " Hz of [" +
                   num(options.min_frequency_hz) + ", " + num(options.max_frequency_hz) +
                   "] Hz): no breathing in the band";
    return model;  // its points as analysed: none breathing
  }

  // 5. Which points breathe, on the fitted motion against the static
  // triangulation from the same (corrected) poses; phases for absolute time,
  // a deterministic sign of the direction; residuals as perpendicular
  // distances of the rays.
  const auto pose_of = [&](const RayObservation& o) {
    if (o.frame < 0) return o.T_world_camera;
    const double* d = delta[static_cast<std::size_t>(o.frame)].data();
    const Eigen::Vector3d r(d[0], d[1], d[2]);
    Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
    if (r.norm() > 0) D.linear() = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix();
    D.translation() = Eigen::Vector3d(d[3], d[4], d[5]);
    return Eigen::Isometry3d(o.T_world_camera * D);
  };
  model.frequency_hz = omega / (2 * M_PI);
  // With the frames' poses corrected, a motion common to every point is told
  // from the cameras' own only by the arm's measurements: its fitted sinusoid
  // is uncertain by about sigma * sqrt(2 / frames) (the pose noise at the
  // point's depth), and every point, static ones too, shows that much. A
  // breathing point moves more than `common_motion_sigmas` of it.
  double translation_var = 0.0, rotation_var = 0.0;
  for (std::size_t k = 0; k < frames.size(); ++k)
    if (frame_used[k]) {
      translation_var += frames[k].translation_sigma * frames[k].translation_sigma;
      rotation_var += frames[k].rotation_sigma_rad * frames[k].rotation_sigma_rad;
    }
  const auto common_motion_floor = [&](double depth) {
    if (used_frames == 0) return 0.0;
    const double per_frame = (translation_var + rotation_var * depth * depth) / used_frames;
    return options.common_motion_sigmas * std::sqrt(per_frame * 2.0 / used_frames);
  };
  double ss_3d = 0, ss_static = 0, ss_image = 0;
  std::size_t n_rays = 0, n_residuals = 0;
  for (Start& s : starts) {
    const PointRays& p = points[s.point];
    BreathingPoint& b = model.points[s.point];
    std::vector<Eigen::Vector3d> origin, direction;
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (const RayObservation* o : p.observations) {
      const Eigen::Isometry3d T = pose_of(*o);
      origin.push_back(T.translation());
      direction.push_back((T.linear() * Eigen::Vector3d(o->xn.x(), o->xn.y(), 1.0)).normalized());
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - direction.back() * direction.back().transpose();
      A += P;
      rhs += P * origin.back();
    }
    const Eigen::Vector3d rest = A.ldlt().solve(rhs);
    const Eigen::Vector3d m(s.mv[0], s.mv[1], s.mv[2]), v(s.mv[3], s.mv[4], s.mv[5]);
    double ss = 0, ss_rest = 0, ss_img = 0;
    for (std::size_t j = 0; j < p.tau.size(); ++j) {
      const Eigen::Vector3d X = m + v * std::sin(omega * p.tau[j] + phi);
      ss += perpendicular(direction[j], X - origin[j]).squaredNorm();
      ss_rest += perpendicular(direction[j], rest - origin[j]).squaredNorm();
      const RayObservation& o = *p.observations[j];
      const Eigen::Vector3d Xc = pose_of(o).inverse() * X;
      ss_img += ((Xc.head<2>() / Xc.z() - o.xn) / o.sigma).squaredNorm();
    }
    b.breathing = rest.allFinite() && v.norm() > common_motion_floor(p.depth) &&
                  is_breathing(ss_rest, ss, p.tau.size(), v.norm(), p.span, model.frequency_hz);
    if (!b.breathing) {
      b.centre = rest.allFinite() ? rest : p.rest;
      b.rms = std::sqrt(ss_rest / static_cast<double>(p.tau.size()));
      continue;
    }
    double point_phi = phi;
    b.amplitude = v.norm();
    b.direction = v / b.amplitude;
    Eigen::Index largest = 0;
    b.direction.cwiseAbs().maxCoeff(&largest);
    if (b.direction[largest] < 0) {
      b.direction = -b.direction;
      point_phi += M_PI;
    }
    b.phase = wrap_phase(point_phi - omega * t_ref);
    b.centre = m;
    b.rms = std::sqrt(ss / static_cast<double>(p.tau.size()));
    b.explained = ss_rest > 0 ? std::max(0.0, 1.0 - ss / ss_rest) : 0.0;
    ++model.breathing_points;
    ss_3d += ss;
    ss_static += ss_rest;
    ss_image += ss_img;
    n_rays += p.tau.size();
    n_residuals += 2 * p.tau.size();
  }
  if (model.breathing_points == 0) {
    model.reason = "no point's fitted motion is significant at " + num(model.frequency_hz) + " Hz";
    model.frequency_hz = 0.0;
    return model;
  }
  model.residual_rms_3d = std::sqrt(ss_3d / static_cast<double>(n_rays));
  model.static_rms_3d = std::sqrt(ss_static / static_cast<double>(n_rays));
  model.residual_rms = std::sqrt(ss_image / static_cast<double>(n_residuals));
  model.valid = true;
  return model;
}

}  // namespace mspipe::slam
