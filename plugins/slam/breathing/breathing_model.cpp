#include "breathing/breathing_model.hpp"

#include <filesystem>
#include <fstream>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include <ceres/ceres.h>
#include <Eigen/Eigenvalues>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace mspipe::slam {

namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

double wrap_phase(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0) a += 2.0 * M_PI;
  return a - M_PI;
}

std::string BreathingModelOptions::validate() const {
  if (!(min_frequency_hz > 0)) return "min_frequency_hz = " + num(min_frequency_hz) + " must be > 0";
  if (!(max_frequency_hz > min_frequency_hz))
    return "max_frequency_hz = " + num(max_frequency_hz) + " must be above min_frequency_hz = " + num(min_frequency_hz);
  if (!(frequency_margin > 0 && frequency_margin <= 1))
    return "frequency_margin = " + num(frequency_margin) + " is outside (0, 1]";
  if (min_samples < 5) return "min_samples = " + std::to_string(min_samples) + " is below the minimum 5";
  if (!(min_cycles > 0)) return "min_cycles = " + num(min_cycles) + " must be > 0";
  if (!(min_explained >= 0 && min_explained < 1)) return "min_explained = " + num(min_explained) + " is outside [0, 1)";
  if (!(min_amplitude >= 0)) return "min_amplitude = " + num(min_amplitude) + " is below the minimum 0";
  if (max_iterations < 1) return "max_iterations = " + std::to_string(max_iterations) + " is below the minimum 1";
  return {};
}

const BreathingPoint* BreathingModel::find(std::uint64_t id) const {
  auto it = std::lower_bound(points.begin(), points.end(), id,
                             [](const BreathingPoint& p, std::uint64_t x) { return p.id < x; });
  return it != points.end() && it->id == id ? &*it : nullptr;
}

double BreathingModel::displacement(const BreathingPoint& point, double t) const {
  if (!point.breathing) return 0.0;
  return point.amplitude * std::sin(2.0 * M_PI * frequency_hz * t + point.phase);
}

std::optional<Eigen::Vector3d> BreathingModel::predict(std::uint64_t id, double t) const {
  const BreathingPoint* p = find(id);
  if (p == nullptr) return std::nullopt;
  return Eigen::Vector3d(p->centre + p->direction * displacement(*p, t));
}

namespace {

// One track reduced to its principal axis: y_j = (p_j - m) . u at tau_j = t_j - t_ref.
struct Signal {
  std::uint64_t id = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  std::vector<int> time_index;  // into the shared time table
  std::vector<double> tau, y;
  double span = 0.0, sst = 0.0;  // time span; sum of squares of y around its mean
  const BreathingTrack* track = nullptr;
};

// y ~ c + A sin(w tau) + B cos(w tau), least squares.
struct SineFit {
  double c = 0, A = 0, B = 0, sse = 0, ess = 0;
  double amplitude() const { return std::hypot(A, B); }
  double phase() const { return std::atan2(B, A); }  // A sin + B cos = R sin(w tau + phase)
};

SineFit fit_sine(const Signal& s, const std::vector<double>& sin_t, const std::vector<double>& cos_t) {
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double yy = 0;
  for (std::size_t j = 0; j < s.y.size(); ++j) {
    const std::size_t k = static_cast<std::size_t>(s.time_index[j]);
    const Eigen::Vector3d x(1.0, sin_t[k], cos_t[k]);
    N.noalias() += x * x.transpose();
    b.noalias() += x * s.y[j];
    yy += s.y[j] * s.y[j];
  }
  SineFit f;
  const Eigen::Vector3d beta = N.ldlt().solve(b);
  if (!beta.allFinite()) return f;
  f.c = beta[0];
  f.A = beta[1];
  f.B = beta[2];
  f.sse = std::max(0.0, yy - beta.dot(b));  // normal equations: y'y - beta' X'y
  f.ess = std::max(0.0, s.sst - f.sse);
  return f;
}

// r_j = sqrt(v_j) (C + a sin(w tau_j + phi) - y_j), with analytic derivatives:
// w is shared (block 0), {C, a, phi} is the point's (block 1). The weights v_j
// are the robust loss's, per sample (a Ceres loss function would act on the
// whole track's squared norm, one residual block).
class SineTrackCost : public ceres::CostFunction {
 public:
  SineTrackCost(const Signal* s, const std::vector<double>* sqrt_weights) : s_(s), w_(sqrt_weights) {
    set_num_residuals(static_cast<int>(s->y.size()));
    mutable_parameter_block_sizes()->push_back(1);
    mutable_parameter_block_sizes()->push_back(3);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double w = parameters[0][0];
    const double C = parameters[1][0], a = parameters[1][1], phi = parameters[1][2];
    for (std::size_t j = 0; j < s_->y.size(); ++j) {
      const double arg = w * s_->tau[j] + phi;
      const double sn = std::sin(arg), cs = std::cos(arg), v = (*w_)[j];
      residuals[j] = v * (C + a * sn - s_->y[j]);
      if (jacobians != nullptr) {
        if (jacobians[0] != nullptr) jacobians[0][j] = v * a * cs * s_->tau[j];
        if (jacobians[1] != nullptr) {
          jacobians[1][3 * j + 0] = v;
          jacobians[1][3 * j + 1] = v * sn;
          jacobians[1][3 * j + 2] = v * a * cs;
        }
      }
    }
    return true;
  }

 private:
  const Signal* s_;
  const std::vector<double>* w_;
};

}  // namespace

BreathingModel fit_breathing_model(const BreathingTracks& tracks, const BreathingModelOptions& options) {
  if (std::string e = options.validate(); !e.empty()) throw std::invalid_argument("breathing model: " + e);
  BreathingModel model;

  // The shared time table: tracks from a SLAM are sampled at frame times, so
  // sines are computed once per time and frequency, not per sample.
  std::vector<double> times;
  for (const auto& [id, track] : tracks) {
    if (track.t.size() != track.p.size())
      throw std::invalid_argument("breathing model: track " + std::to_string(id) + " has " +
                                  std::to_string(track.t.size()) + " times and " + std::to_string(track.p.size()) +
                                  " positions");
    if (static_cast<int>(track.t.size()) >= options.min_samples)
      times.insert(times.end(), track.t.begin(), track.t.end());
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  if (times.empty()) {
    model.reason = "no track has at least " + std::to_string(options.min_samples) + " samples";
    return model;
  }
  const double t_ref = 0.5 * (times.front() + times.back());  // decorrelates frequency and phase
  std::vector<double> tau_table(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) tau_table[k] = times[k] - t_ref;

  // Each track's principal axis and its 1-D signal.
  std::vector<Signal> signals;
  double longest = 0.0;
  for (const auto& [id, track] : tracks) {
    const std::size_t n = track.t.size();
    if (static_cast<int>(n) < options.min_samples) continue;
    Signal s;
    s.id = id;
    s.track = &track;
    for (const Eigen::Vector3d& p : track.p) s.mean += p;
    s.mean /= static_cast<double>(n);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const Eigen::Vector3d& p : track.p) cov.noalias() += (p - s.mean) * (p - s.mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    s.direction = eig.eigenvectors().col(2).normalized();  // largest eigenvalue last
    Eigen::Index largest = 0;
    s.direction.cwiseAbs().maxCoeff(&largest);
    if (s.direction[largest] < 0) s.direction = -s.direction;  // a deterministic sign
    double lo = track.t.front(), hi = track.t.front(), ymean = 0;
    for (std::size_t j = 0; j < n; ++j) {
      s.time_index.push_back(
          static_cast<int>(std::lower_bound(times.begin(), times.end(), track.t[j]) - times.begin()));
      s.tau.push_back(track.t[j] - t_ref);
      s.y.push_back((track.p[j] - s.mean).dot(s.direction));
      ymean += s.y.back();
      lo = std::min(lo, track.t[j]);
      hi = std::max(hi, track.t[j]);
    }
    ymean /= static_cast<double>(n);
    for (double y : s.y) s.sst += (y - ymean) * (y - ymean);
    s.span = hi - lo;
    longest = std::max(longest, s.span);
    signals.push_back(std::move(s));
  }
  if (longest <= 0) {
    model.reason = "the tracks span no time";
    return model;
  }

  // The summed periodogram (explained sum of squares of a sine at f) over the
  // band, on a grid ten times finer than the resolution 1/T, peak refined by a parabola.
  const double df = std::min(1.0 / (10.0 * longest), (options.max_frequency_hz - options.min_frequency_hz) / 20.0);
  std::vector<double> grid, power;
  std::vector<double> sin_t(times.size()), cos_t(times.size());
  auto tables = [&](double f) {
    const double w = 2.0 * M_PI * f;
    for (std::size_t k = 0; k < times.size(); ++k) {
      sin_t[k] = std::sin(w * tau_table[k]);
      cos_t[k] = std::cos(w * tau_table[k]);
    }
  };
  for (double f = options.min_frequency_hz; f <= options.max_frequency_hz + 1e-12; f += df) {
    tables(f);
    double total = 0;
    for (const Signal& s : signals) total += fit_sine(s, sin_t, cos_t).ess;
    grid.push_back(f);
    power.push_back(total);
  }
  const std::size_t peak = static_cast<std::size_t>(std::max_element(power.begin(), power.end()) - power.begin());
  double f0 = grid[peak];
  if (peak > 0 && peak + 1 < grid.size()) {
    const double a = power[peak - 1], b = power[peak], c = power[peak + 1];
    const double denom = a - 2 * b + c;
    if (denom < 0) f0 += 0.5 * df * (a - c) / denom;
  }
  model.periodogram_peak_hz = f0;

  // Classify at the peak frequency and start each breathing point there.
  tables(f0);
  struct Start {
    std::size_t signal;
    double params[3];  // C, a, phi (relative to t_ref)
  };
  std::vector<Start> starts;
  std::vector<double> abs_residuals;  // of the breathing points' linear fits, for a robust noise scale
  double best_explained = 0;
  model.points.reserve(signals.size());
  for (std::size_t i = 0; i < signals.size(); ++i) {
    const Signal& s = signals[i];
    const SineFit fit = fit_sine(s, sin_t, cos_t);
    const double explained = s.sst > 0 ? fit.ess / s.sst : 0.0;
    best_explained = std::max(best_explained, explained);
    BreathingPoint p;
    p.id = s.id;
    p.samples = static_cast<int>(s.y.size());
    p.explained = explained;
    p.centre = s.mean;
    p.direction = s.direction;
    p.breathing = explained >= options.min_explained && fit.amplitude() >= options.min_amplitude &&
                  fit.amplitude() > 0 && s.span * f0 >= options.min_cycles;
    if (p.breathing) {
      starts.push_back({i, {fit.c, fit.amplitude(), fit.phase()}});
      for (std::size_t j = 0; j < s.y.size(); ++j) {
        const std::size_t k = static_cast<std::size_t>(s.time_index[j]);
        abs_residuals.push_back(std::abs(s.y[j] - (fit.c + fit.A * sin_t[k] + fit.B * cos_t[k])));
      }
    }
    model.points.push_back(p);
  }
  if (starts.empty()) {
    model.reason = "no point moves periodically in [" + num(options.min_frequency_hz) + ", " +
                   num(options.max_frequency_hz) + "] Hz: the best explains " + num(best_explained) +
                   " of its motion at the periodogram peak " + num(f0) + " Hz (needs " + num(options.min_explained) +
                   ")";
    for (BreathingPoint& p : model.points) {
      double ss = 0;
      for (const Eigen::Vector3d& q : tracks.at(p.id).p) ss += (q - p.centre).squaredNorm();
      p.rms = std::sqrt(ss / std::max(1, p.samples));
    }
    return model;
  }

  // The joint fit: shared, bounded w; per point C, a, phi. With the robust
  // loss, iteratively reweighted: Huber weights at 3 noise sigmas from the
  // current fit's residuals (the noise scale from the median absolute
  // residual of the start, so that jumps in the tracks do not inflate it).
  double omega = 2.0 * M_PI * f0;
  std::nth_element(abs_residuals.begin(), abs_residuals.begin() + static_cast<std::ptrdiff_t>(abs_residuals.size() / 2),
                   abs_residuals.end());
  const double huber = 3.0 * 1.4826 * abs_residuals[abs_residuals.size() / 2];
  std::vector<std::vector<double>> sqrt_weights(starts.size());
  for (std::size_t b = 0; b < starts.size(); ++b) sqrt_weights[b].assign(signals[starts[b].signal].y.size(), 1.0);
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (std::size_t b = 0; b < starts.size(); ++b)
    problem.AddResidualBlock(new SineTrackCost(&signals[starts[b].signal], &sqrt_weights[b]), nullptr, &omega,
                             starts[b].params);
  const double f_lo = std::max(options.min_frequency_hz, f0 * (1.0 - options.frequency_margin));
  const double f_hi = std::min(options.max_frequency_hz, f0 * (1.0 + options.frequency_margin));
  problem.SetParameterLowerBound(&omega, 0, 2.0 * M_PI * std::min(f_lo, f0));
  problem.SetParameterUpperBound(&omega, 0, 2.0 * M_PI * std::max(f_hi, f0));
  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type = ceres::DENSE_SCHUR;  // eliminates the per-point blocks; w is the only shared one
  solver.max_num_iterations = options.max_iterations;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  const int rounds = options.robust_loss && huber > 0 ? 5 : 1;
  model.iterations = 0;
  for (int round = 0; round < rounds; ++round) {
    if (round > 0 || rounds > 1) {
      for (std::size_t b = 0; b < starts.size(); ++b) {
        const Signal& s = signals[starts[b].signal];
        const double* q = starts[b].params;
        for (std::size_t j = 0; j < s.y.size(); ++j) {
          const double r = std::abs(q[0] + q[1] * std::sin(omega * s.tau[j] + q[2]) - s.y[j]);
          sqrt_weights[b][j] = r <= huber ? 1.0 : std::sqrt(huber / r);
        }
      }
    }
    ceres::Solve(solver, &problem, &summary);
    model.iterations += static_cast<int>(summary.iterations.size());
    if (!summary.IsSolutionUsable()) break;
  }
  model.frequency_hz = omega / (2.0 * M_PI);
  if (!std::isfinite(model.frequency_hz) || !summary.IsSolutionUsable()) {
    model.reason = "the Levenberg-Marquardt fit failed: " + summary.message;
    return model;
  }

  // Store the fitted points (phase for absolute time) and the residuals.
  double sum_1d = 0, sum_3d = 0, sum_static = 0;
  std::size_t n_samples = 0;
  for (Start& st : starts) {
    const Signal& s = signals[st.signal];
    BreathingPoint& p = model.points[st.signal];
    double C = st.params[0], a = st.params[1], phi = st.params[2];
    if (a < 0) {
      a = -a;
      phi += M_PI;
    }
    p.amplitude = a;
    p.phase = wrap_phase(phi - omega * t_ref);
    p.centre = s.mean + s.direction * C;
    double ss1 = 0, ss3 = 0, ss_static = 0;
    for (std::size_t j = 0; j < s.y.size(); ++j) {
      const double fit_y = C + a * std::sin(omega * s.tau[j] + phi);
      ss1 += (s.y[j] - fit_y) * (s.y[j] - fit_y);
      const Eigen::Vector3d& q = s.track->p[j];
      ss3 += (q - (s.mean + s.direction * fit_y)).squaredNorm();
      ss_static += (q - s.mean).squaredNorm();
    }
    p.explained = s.sst > 0 ? std::max(0.0, 1.0 - ss1 / s.sst) : 0.0;
    p.rms = std::sqrt(ss3 / static_cast<double>(s.y.size()));
    sum_1d += ss1;
    sum_3d += ss3;
    sum_static += ss_static;
    n_samples += s.y.size();
  }
  for (BreathingPoint& p : model.points) {
    if (p.breathing) continue;
    double ss = 0;
    for (const Eigen::Vector3d& q : tracks.at(p.id).p) ss += (q - p.centre).squaredNorm();
    p.rms = std::sqrt(ss / std::max(1, p.samples));
  }
  model.breathing_points = static_cast<int>(starts.size());
  model.residual_rms = std::sqrt(sum_1d / static_cast<double>(n_samples));
  model.residual_rms_3d = std::sqrt(sum_3d / static_cast<double>(n_samples));
  model.static_rms_3d = std::sqrt(sum_static / static_cast<double>(n_samples));
  model.valid = true;
  return model;
}

// --- plot -------------------------------------------------------------------------

namespace {

std::string fixed(double v, int digits) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

void put(cv::Mat& img, const std::string& text, cv::Point at, double scale = 0.45, int thickness = 1) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(30, 30, 30), thickness, cv::LINE_AA);
}

}  // namespace

cv::Mat render_breathing_plot(const BreathingModel& model, const BreathingTracks& tracks, int max_points,
                              cv::Size size) {
  cv::Mat img(size, CV_8UC3, cv::Scalar(255, 255, 255));
  const std::string title = model.valid
                                ? "breathing " + fixed(model.rate_per_minute(), 2) + " /min (" +
                                      fixed(model.frequency_hz, 4) + " Hz), " + std::to_string(model.breathing_points) +
                                      " breathing points, fit RMS " + fixed(1000.0 * model.residual_rms, 3) + " mm"
                                : "no breathing model: " + model.reason;
  put(img, title, {12, 22}, 0.5, 1);
  std::vector<const BreathingPoint*> shown;
  for (const BreathingPoint& p : model.points)
    if (p.breathing && tracks.count(p.id)) shown.push_back(&p);
  std::sort(shown.begin(), shown.end(), [](const BreathingPoint* a, const BreathingPoint* b) {
    return a->amplitude != b->amplitude ? a->amplitude > b->amplitude : a->id < b->id;
  });
  if (static_cast<int>(shown.size()) > max_points) shown.resize(static_cast<std::size_t>(std::max(0, max_points)));
  if (shown.empty()) return img;

  const int top = 36, left = 70, right = 16, gap = 30;
  const int panel_h =
      (size.height - top - 24 - gap * (static_cast<int>(shown.size()) - 1)) / static_cast<int>(shown.size());
  const int panel_w = size.width - left - right;
  for (std::size_t k = 0; k < shown.size(); ++k) {
    const BreathingPoint& p = *shown[k];
    const BreathingTrack& track = tracks.at(p.id);
    const int y0 = top + static_cast<int>(k) * (panel_h + gap);
    double t_lo = *std::min_element(track.t.begin(), track.t.end());
    double t_hi = *std::max_element(track.t.begin(), track.t.end());
    if (t_hi <= t_lo) t_hi = t_lo + 1;
    // Displacement along the point's direction from its centre, in mm.
    std::vector<double> measured;
    for (const Eigen::Vector3d& q : track.p) measured.push_back(1000.0 * (q - p.centre).dot(p.direction));
    double v_lo = -1000.0 * p.amplitude, v_hi = 1000.0 * p.amplitude;
    for (double v : measured) {
      v_lo = std::min(v_lo, v);
      v_hi = std::max(v_hi, v);
    }
    if (v_hi - v_lo < 1e-9) v_hi = v_lo + 1;
    const double pad = 0.08 * (v_hi - v_lo);
    v_lo -= pad;
    v_hi += pad;
    auto X = [&](double t) { return left + static_cast<int>(std::lround((t - t_lo) / (t_hi - t_lo) * panel_w)); };
    auto Y = [&](double v) { return y0 + static_cast<int>(std::lround((v_hi - v) / (v_hi - v_lo) * panel_h)); };
    cv::rectangle(img, {left, y0}, {left + panel_w, y0 + panel_h}, cv::Scalar(120, 120, 120), 1);
    cv::line(img, {left, Y(0)}, {left + panel_w, Y(0)}, cv::Scalar(220, 220, 220), 1);
    put(img, fixed(v_hi, 1), {8, y0 + 12}, 0.4);
    put(img, fixed(v_lo, 1), {8, y0 + panel_h}, 0.4);
    put(img, "mm", {8, y0 + panel_h / 2 + 5}, 0.4);
    put(img,
        "point " + std::to_string(p.id) + ": amplitude " + fixed(1000.0 * p.amplitude, 2) + " mm, phase " +
            fixed(p.phase, 2) + " rad, R^2 " + fixed(p.explained, 3),
        {left + 6, y0 + 16}, 0.42);
    // The fit: a dense red line.
    std::vector<cv::Point> line;
    const int steps = std::max(2, panel_w);
    for (int i = 0; i <= steps; ++i) {
      const double t = t_lo + (t_hi - t_lo) * i / steps;
      line.emplace_back(X(t), Y(1000.0 * model.displacement(p, t)));
    }
    cv::polylines(img, line, false, cv::Scalar(0, 0, 220), 2, cv::LINE_AA);
    // The measurements: blue dots.
    for (std::size_t j = 0; j < track.t.size(); ++j)
      cv::circle(img, {X(track.t[j]), Y(measured[j])}, 2, cv::Scalar(200, 60, 0), cv::FILLED, cv::LINE_AA);
    if (k + 1 == shown.size()) {
      put(img, fixed(t_lo, 1) + " s", {left - 10, y0 + panel_h + 16}, 0.4);
      put(img, fixed(t_hi, 1) + " s", {left + panel_w - 40, y0 + panel_h + 16}, 0.4);
      put(img, "blue: measured, red: fitted", {left + panel_w / 2 - 90, y0 + panel_h + 16}, 0.4);
    }
  }
  return img;
}

void write_breathing_plot(const std::string& path, const BreathingModel& model, const BreathingTracks& tracks,
                          int max_points) {
  const cv::Mat img = render_breathing_plot(model, tracks, max_points);
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write the breathing plot " + path + ": " + e.what());
  }
  if (!ok) throw std::runtime_error("cannot write the breathing plot " + path);
}

void write_breathing_model(const std::string& path, const BreathingModel& model) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) throw std::runtime_error("cannot write the breathing model " + path);
    f.precision(9);
    f << "# Breathing-motion model (thesis eq. 7.1): P_i(t) = centre_i + direction_i * amplitude_i * sin(2 pi "
         "frequency_hz t + phase_i)\n";
    f << "valid: " << (model.valid ? "true" : "false") << "\n";
    if (!model.valid) f << "reason: \"" << model.reason << "\"\n";
    f << "frequency_hz: " << model.frequency_hz << "\n";
    f << "rate_per_minute: " << model.rate_per_minute() << "\n";
    f << "periodogram_peak_hz: " << model.periodogram_peak_hz << "\n";
    f << "breathing_points: " << model.breathing_points << "\n";
    f << "residual_rms: " << model.residual_rms << "\n";
    f << "residual_rms_3d: " << model.residual_rms_3d << "\n";
    f << "static_rms_3d: " << model.static_rms_3d << "\n";
    f << "points:\n";
    for (const BreathingPoint& p : model.points) {
      f << "  - {id: " << p.id << ", breathing: " << (p.breathing ? "true" : "false") << ", centre: [" << p.centre.x()
        << ", " << p.centre.y() << ", " << p.centre.z() << "], direction: [" << p.direction.x() << ", "
        << p.direction.y() << ", " << p.direction.z() << "], amplitude: " << p.amplitude << ", phase: " << p.phase
        << ", explained: " << p.explained << ", rms: " << p.rms << ", samples: " << p.samples << "}\n";
    }
    f.flush();
    if (!f) throw std::runtime_error("cannot write the breathing model " + path);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot write the breathing model " + path + ": " + ec.message());
}

}  // namespace mspipe::slam
