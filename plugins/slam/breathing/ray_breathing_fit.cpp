#include "breathing/ray_breathing_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <ceres/ceres.h>

#include <Eigen/Dense>

namespace mspipe::slam {

namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0) a += 2.0 * M_PI;
  return a - M_PI;
}

/// A point's rays in the world: origins, unit directions, times from t_ref.
struct PointRays {
  std::uint64_t id = 0;
  const std::vector<RayObservation>* observations = nullptr;
  std::vector<Eigen::Vector3d> origin, direction;
  std::vector<double> tau;
  double span = 0.0;
  Eigen::Vector3d rest = Eigen::Vector3d::Zero();  // the static triangulation
  double ss_static = 0.0;                          // its squared perpendicular distances
  double weight = 1.0;                             // 1 / (depth sigma)^2: distances in observation sigmas
};

Eigen::Vector3d perpendicular(const Eigen::Vector3d& r, const Eigen::Vector3d& d) { return d - r * r.dot(d); }

/// The linear fit m + b sin(w tau) + c cos(w tau) to a point's rays (9
/// unknowns; the squared perpendicular distances summed), its residual.
struct LinearFit {
  Eigen::Vector3d m, b, c;
  double ss = 0.0;
};

LinearFit fit_linear(const PointRays& p, double omega) {
  Eigen::Matrix<double, 9, 9> N = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Matrix<double, 9, 1> rhs = Eigen::Matrix<double, 9, 1>::Zero();
  for (std::size_t j = 0; j < p.tau.size(); ++j) {
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - p.direction[j] * p.direction[j].transpose();
    const double s = std::sin(omega * p.tau[j]), c = std::cos(omega * p.tau[j]);
    const double w[3] = {1.0, s, c};
    const Eigen::Vector3d Po = P * p.origin[j];
    for (int a = 0; a < 3; ++a) {
      rhs.segment<3>(3 * a) += w[a] * Po;
      for (int b = 0; b < 3; ++b) N.block<3, 3>(3 * a, 3 * b) += w[a] * w[b] * P;
    }
  }
  // The motion along a ray is seen only through the other rays' directions:
  // a whisper of damping keeps an unseen component at zero, not at infinity.
  const double damping = 1e-9 * N.trace() / 9.0;
  for (int k = 3; k < 9; ++k) N(k, k) += damping;
  const Eigen::Matrix<double, 9, 1> x = N.ldlt().solve(rhs);
  LinearFit f;
  f.m = x.segment<3>(0);
  f.b = x.segment<3>(3);
  f.c = x.segment<3>(6);
  for (std::size_t j = 0; j < p.tau.size(); ++j) {
    const Eigen::Vector3d X = f.m + f.b * std::sin(omega * p.tau[j]) + f.c * std::cos(omega * p.tau[j]) - p.origin[j];
    f.ss += perpendicular(p.direction[j], X).squaredNorm();
  }
  return f;
}

struct BreathingRayCost {
  BreathingRayCost(const RayObservation& o, double time)
      : R_cw(o.T_world_camera.linear().transpose()),
        centre(o.T_world_camera.translation()),
        xn(o.xn),
        inv_sigma(1.0 / o.sigma),
        tau(time) {}
  template <typename T>
  bool operator()(const T* omega, const T* m, const T* v, const T* phi, T* residual) const {
    const T s = ceres::sin(omega[0] * tau + phi[0]);
    Eigen::Matrix<T, 3, 1> P;
    for (int k = 0; k < 3; ++k) P[k] = m[k] + v[k] * s - centre[k];
    const Eigen::Matrix<T, 3, 1> X = R_cw.cast<T>() * P;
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

struct StaticRayCost {
  explicit StaticRayCost(const RayObservation& o)
      : R_cw(o.T_world_camera.linear().transpose()),
        centre(o.T_world_camera.translation()),
        xn(o.xn),
        inv_sigma(1.0 / o.sigma) {}
  template <typename T>
  bool operator()(const T* m, T* residual) const {
    Eigen::Matrix<T, 3, 1> P;
    for (int k = 0; k < 3; ++k) P[k] = m[k] - centre[k];
    const Eigen::Matrix<T, 3, 1> X = R_cw.cast<T>() * P;
    if (X[2] <= T(1e-9)) return false;
    residual[0] = (X[0] / X[2] - xn[0]) * inv_sigma;
    residual[1] = (X[1] / X[2] - xn[1]) * inv_sigma;
    return true;
  }
  Eigen::Matrix3d R_cw;
  Eigen::Vector3d centre;
  Eigen::Vector2d xn;
  double inv_sigma;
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
  if (!(huber_sigmas >= 0)) return "huber_sigmas = " + num(huber_sigmas) + " is below the minimum 0";
  if (max_iterations < 1) return "max_iterations = " + std::to_string(max_iterations) + " is below the minimum 1";
  return {};
}

BreathingModel fit_breathing_model_from_rays(const RayTracks& tracks, const RayBreathingFitOptions& options) {
  if (std::string e = options.validate(); !e.empty()) throw std::invalid_argument("ray breathing fit: " + e);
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
    p.observations = &obs;
    Eigen::Vector3d mean_direction = Eigen::Vector3d::Zero();
    double lo = obs.front().t, hi = obs.front().t, sigma = 0.0;
    for (const RayObservation& o : obs) {
      p.origin.push_back(o.T_world_camera.translation());
      p.direction.push_back((o.T_world_camera.linear() * Eigen::Vector3d(o.xn.x(), o.xn.y(), 1.0)).normalized());
      mean_direction += p.direction.back();
      p.tau.push_back(o.t - t_ref);
      lo = std::min(lo, o.t);
      hi = std::max(hi, o.t);
      sigma += o.sigma;
    }
    mean_direction.normalize();
    double min_cos = 1.0;
    for (const Eigen::Vector3d& r : p.direction) min_cos = std::min(min_cos, r.dot(mean_direction));
    if (min_cos > min_cos_spread) continue;  // rays too parallel to place the point in depth
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (std::size_t j = 0; j < p.origin.size(); ++j) {
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - p.direction[j] * p.direction[j].transpose();
      A += P;
      rhs += P * p.origin[j];
    }
    p.rest = A.ldlt().solve(rhs);
    double depth = 0.0;
    for (std::size_t j = 0; j < p.origin.size(); ++j) {
      p.ss_static += perpendicular(p.direction[j], p.rest - p.origin[j]).squaredNorm();
      depth += p.direction[j].dot(p.rest - p.origin[j]);
    }
    depth /= static_cast<double>(p.origin.size());
    sigma /= static_cast<double>(obs.size());
    if (!(depth > 0) || !p.rest.allFinite()) continue;  // behind the cameras: not a point they see
    p.weight = 1.0 / (depth * depth * sigma * sigma);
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
  // the perpendicular distances by a sinusoid at f, on a grid ten times
  // finer than the resolution 1/T, the peak refined by a parabola.
  const double df = std::min(1.0 / (10.0 * longest), (options.max_frequency_hz - options.min_frequency_hz) / 20.0);
  std::vector<double> grid, power;
  for (double f = options.min_frequency_hz; f <= options.max_frequency_hz + 1e-12; f += df) {
    double total = 0.0;
    for (const PointRays& p : points) total += p.weight * std::max(0.0, p.ss_static - fit_linear(p, 2 * M_PI * f).ss);
    grid.push_back(f);
    power.push_back(total);
  }
  const auto peak = static_cast<std::size_t>(std::max_element(power.begin(), power.end()) - power.begin());
  double f0 = grid[peak];
  if (peak > 0 && peak + 1 < grid.size()) {
    const double a = power[peak - 1], b = power[peak], c = power[peak + 1];
    const double denom = a - 2 * b + c;
    if (denom < 0) f0 += 0.5 * df * (a - c) / denom;
  }
  model.periodogram_peak_hz = f0;

  // 3. Classification and starts at the peak.
  struct Start {
    std::size_t point;
    double m[3], v[3], phi;
  };
  std::vector<Start> starts;
  std::vector<double> static_m(3 * points.size());
  double best_explained = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const PointRays& p = points[i];
    const LinearFit fit = fit_linear(p, 2 * M_PI * f0);
    const double explained = p.ss_static > 0 ? std::max(0.0, 1.0 - fit.ss / p.ss_static) : 0.0;
    best_explained = std::max(best_explained, explained);
    Eigen::Matrix<double, 3, 2> M;
    M << fit.b, fit.c;
    const Eigen::JacobiSVD<Eigen::Matrix<double, 3, 2>> svd(M, Eigen::ComputeFullU);
    const Eigen::Vector3d u = svd.matrixU().col(0);
    const double alpha = u.dot(fit.b), beta = u.dot(fit.c);
    const double amplitude = std::hypot(alpha, beta);
    BreathingPoint b = static_point(p);
    b.explained = explained;
    // F statistic of the motion's six parameters against what the fit leaves
    // (three per ray: the perpendicular distance has two degrees of freedom).
    const double dof = std::max(1.0, 2.0 * static_cast<double>(p.tau.size()) - 9.0);
    const double f_statistic = fit.ss > 0 ? ((p.ss_static - fit.ss) / 6.0) / (fit.ss / dof) : 0.0;
    b.breathing = f_statistic >= options.min_f_statistic && explained >= options.min_explained &&
                  amplitude >= options.min_amplitude && amplitude > 0 && p.span * f0 >= options.min_cycles;
    if (b.breathing) {
      Start s{i, {fit.m.x(), fit.m.y(), fit.m.z()}, {0, 0, 0}, std::atan2(beta, alpha)};
      for (int k = 0; k < 3; ++k) s.v[k] = amplitude * u[k];
      starts.push_back(s);
    } else {
      for (int k = 0; k < 3; ++k) static_m[3 * i + k] = p.rest[k];
    }
    model.points.push_back(b);
  }

  // 4. The joint fit on the image residuals.
  double omega = 2 * M_PI * f0;
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::HuberLoss huber(options.huber_sigmas > 0 ? options.huber_sigmas : 1.0);
  ceres::LossFunction* loss = options.huber_sigmas > 0 ? &huber : nullptr;
  for (Start& s : starts) {
    const PointRays& p = points[s.point];
    for (std::size_t j = 0; j < p.tau.size(); ++j)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BreathingRayCost, 2, 1, 3, 3, 1>(
                                   new BreathingRayCost((*p.observations)[j], p.tau[j])),
                               loss, &omega, s.m, s.v, &s.phi);
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (model.points[i].breathing) continue;
    for (const RayObservation& o : *points[i].observations)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<StaticRayCost, 2, 3>(new StaticRayCost(o)), loss,
                               &static_m[3 * i]);
  }
  if (!starts.empty()) {
    const double f_lo = std::max(options.min_frequency_hz, f0 * (1.0 - options.frequency_margin));
    const double f_hi = std::min(options.max_frequency_hz, f0 * (1.0 + options.frequency_margin));
    problem.SetParameterLowerBound(&omega, 0, 2 * M_PI * std::min(f_lo, f0));
    problem.SetParameterUpperBound(&omega, 0, 2 * M_PI * std::max(f_hi, f0));
  }
  ceres::Solver::Options solver;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // With breathing points the per-point blocks are eliminated around the shared w.
  solver.linear_solver_type = starts.empty() ? ceres::DENSE_QR : ceres::DENSE_SCHUR;
  solver.max_num_iterations = options.max_iterations;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  model.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable() || !std::isfinite(omega)) {
    model.reason = "the Levenberg-Marquardt fit failed: " + summary.message;
    model.points.clear();
    return model;
  }

  // Results: phases for absolute time, a deterministic sign of the direction,
  // residuals as perpendicular distances of the rays.
  model.frequency_hz = starts.empty() ? 0.0 : omega / (2 * M_PI);
  double ss_3d = 0, ss_static = 0, ss_image = 0;
  std::size_t n_rays = 0, n_residuals = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (model.points[i].breathing) continue;
    BreathingPoint& b = model.points[i];
    b.centre = Eigen::Vector3d(static_m[3 * i], static_m[3 * i + 1], static_m[3 * i + 2]);
    double ss = 0;
    for (std::size_t j = 0; j < points[i].tau.size(); ++j)
      ss += perpendicular(points[i].direction[j], b.centre - points[i].origin[j]).squaredNorm();
    b.rms = std::sqrt(ss / static_cast<double>(points[i].tau.size()));
  }
  for (Start& s : starts) {
    const PointRays& p = points[s.point];
    BreathingPoint& b = model.points[s.point];
    Eigen::Vector3d v(s.v[0], s.v[1], s.v[2]);
    double phi = s.phi;
    b.amplitude = v.norm();
    b.direction = b.amplitude > 0 ? Eigen::Vector3d(v / b.amplitude) : Eigen::Vector3d::UnitZ();
    Eigen::Index largest = 0;
    b.direction.cwiseAbs().maxCoeff(&largest);
    if (b.direction[largest] < 0) {
      b.direction = -b.direction;
      phi += M_PI;
    }
    b.phase = wrap_angle(phi - omega * t_ref);
    b.centre = Eigen::Vector3d(s.m[0], s.m[1], s.m[2]);
    double ss = 0;
    for (std::size_t j = 0; j < p.tau.size(); ++j) {
      const Eigen::Vector3d X = b.centre + v * std::sin(omega * p.tau[j] + s.phi);
      ss += perpendicular(p.direction[j], X - p.origin[j]).squaredNorm();
      const RayObservation& o = (*p.observations)[j];
      const Eigen::Vector3d Xc = o.T_world_camera.inverse() * X;
      ss_image += ((Xc.head<2>() / Xc.z() - o.xn) / o.sigma).squaredNorm();
      n_residuals += 2;
    }
    b.rms = std::sqrt(ss / static_cast<double>(p.tau.size()));
    const double explained = p.ss_static > 0 ? std::max(0.0, 1.0 - ss / p.ss_static) : 0.0;
    b.explained = explained;
    ss_3d += ss;
    ss_static += p.ss_static;
    n_rays += p.tau.size();
  }
  model.breathing_points = static_cast<int>(starts.size());
  if (starts.empty()) {
    model.reason = "no point moves periodically in [" + num(options.min_frequency_hz) + ", " +
                   num(options.max_frequency_hz) + "] Hz: the best removes " + num(best_explained) +
                   " of its static residual at the periodogram peak " + num(f0) + " Hz (needs " +
                   num(options.min_explained) + ")";
    return model;
  }
  model.residual_rms_3d = std::sqrt(ss_3d / static_cast<double>(n_rays));
  model.static_rms_3d = std::sqrt(ss_static / static_cast<double>(n_rays));
  model.residual_rms = std::sqrt(ss_image / static_cast<double>(n_residuals));
  model.valid = true;
  return model;
}

}  // namespace mspipe::slam
