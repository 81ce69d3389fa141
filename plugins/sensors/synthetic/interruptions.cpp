#include "interruptions.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace mspipe::synthetic {

namespace {

constexpr const char* kNames[] = {"none",      "withdrawal",     "blackout", "smoke",
                                  "occlusion", "dropped_frames", "low_rate", "elsewhere"};

std::mt19937_64 frame_rng(std::uint64_t seed, std::uint64_t k, std::uint64_t purpose) {
  std::seed_seq s{seed, k, purpose, std::uint64_t{0x1e7e44u}};
  return std::mt19937_64(s);
}

// A zero image like `m` in a new buffer. (Assigning cv::Mat::zeros() to a Mat
// of that size would write into its buffer, which the depth shares with depth_truth.)
cv::Mat zeros_like(const cv::Mat& m) { return cv::Mat(m.size(), m.type(), cv::Scalar::all(0)); }

// No depth anywhere.
void clear_depth(Frame& frame) {
  if (!frame.depth.empty()) frame.depth = zeros_like(frame.depth);
}

// Dark sensor noise: what a camera shows with nothing in front of it.
cv::Mat dark_image(const cv::Mat& like, std::mt19937_64& rng) {
  cv::Mat grey(like.size(), CV_8UC1);
  cv::RNG noise(rng());
  noise.fill(grey, cv::RNG::NORMAL, 3.0, 1.5);
  if (like.channels() == 1) return grey;
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

void blackout(Frame& frame, std::uint64_t seed, std::uint64_t purpose) {
  std::mt19937_64 rng = frame_rng(seed, frame.index, purpose);
  frame.image = dark_image(frame.image, rng);
  if (!frame.right.empty()) frame.right = dark_image(frame.right, rng);
  clear_depth(frame);
  if (!frame.labels.empty()) frame.labels = zeros_like(frame.labels);
  if (!frame.mask.empty()) frame.mask = zeros_like(frame.mask);
}

// A haze of slowly drifting brightness laid over the image with `density`.
cv::Mat smoky(const cv::Mat& image, double density, double t, std::uint64_t seed) {
  // The haze's low-frequency pattern changes once a second, blended between seconds.
  const auto second = static_cast<std::uint64_t>(std::floor(t));
  const double blend = t - std::floor(t);
  cv::Mat grid(6, 8, CV_32F);
  for (int pass = 0; pass < 2; ++pass) {
    std::mt19937_64 rng = frame_rng(seed, second + static_cast<std::uint64_t>(pass), 7);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (int i = 0; i < grid.rows * grid.cols; ++i) {
      const float v = u(rng);
      grid.at<float>(i) =
          pass == 0 ? v * static_cast<float>(1.0 - blend) : grid.at<float>(i) + v * static_cast<float>(blend);
    }
  }
  cv::Mat haze;
  cv::resize(grid, haze, image.size(), 0, 0, cv::INTER_CUBIC);
  cv::Mat blurred;
  const double sigma = 0.5 + 3.0 * density;  // smoke scatters: the image softens as it thickens
  cv::GaussianBlur(image, blurred, cv::Size(), sigma);
  cv::Mat out(image.size(), image.type());
  const auto d = static_cast<float>(density);
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c) {
      const float h = 195.0f + 30.0f * haze.at<float>(r, c);
      const cv::Vec3b& p = blurred.at<cv::Vec3b>(r, c);
      cv::Vec3b& q = out.at<cv::Vec3b>(r, c);
      for (int ch = 0; ch < 3; ++ch) q[ch] = cv::saturate_cast<std::uint8_t>((1.0f - d) * p[ch] + d * h);
    }
  return out;
}

// The region an instrument right in front of the lens covers: a half-plane
// entering from the lower right, turning slowly, cut at the quantile that
// gives `fraction` of the pixels.
cv::Mat occluder_region(cv::Size size, double fraction, double t) {
  const double angle = 0.6 + 0.15 * std::sin(0.7 * t);
  const float a = static_cast<float>(std::cos(angle)), b = static_cast<float>(std::sin(angle));
  cv::Mat s(size, CV_32F);
  for (int r = 0; r < size.height; ++r)
    for (int c = 0; c < size.width; ++c) s.at<float>(r, c) = a * static_cast<float>(c) + b * static_cast<float>(r);
  std::vector<float> v(s.begin<float>(), s.end<float>());
  const auto n = static_cast<std::ptrdiff_t>(v.size());
  const auto cut = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::lround((1.0 - fraction) * n)), 0, n - 1);
  std::nth_element(v.begin(), v.begin() + cut, v.end());
  cv::Mat region = s >= v[static_cast<std::size_t>(cut)];
  if (fraction <= 0.0) region.setTo(0);
  return region;
}

void occlude(Frame& frame, double fraction, double t, int instrument_label, std::uint64_t seed) {
  const cv::Mat region = occluder_region(frame.image.size(), fraction, t);
  std::mt19937_64 rng = frame_rng(seed, frame.index, 11);
  std::normal_distribution<double> n(0.0, 3.0);
  const auto paint = [&](cv::Mat& image) {
    image = image.clone();
    for (int r = 0; r < image.rows; ++r)
      for (int c = 0; c < image.cols; ++c) {
        if (!region.at<std::uint8_t>(r, c)) continue;
        // Brushed metal out of focus: a smooth gradient and a broad highlight band.
        const double across = 0.5 + 0.5 * std::sin(0.004 * (c - r) + 0.3 * t);
        const double level = 95.0 + 60.0 * across * across + n(rng);
        const auto v = cv::saturate_cast<std::uint8_t>(level);
        image.at<cv::Vec3b>(r, c) = cv::Vec3b(v, v, cv::saturate_cast<std::uint8_t>(level + 4.0));
      }
  };
  paint(frame.image);
  if (!frame.right.empty()) paint(frame.right);  // that close, it covers both views alike
  if (!frame.depth.empty()) {
    frame.depth = frame.depth.clone();
    frame.depth.setTo(0.012f, region);  // 12 mm in front of the lens
  }
  if (!frame.labels.empty()) {
    frame.labels = frame.labels.clone();
    frame.labels.setTo(instrument_label, region);
  }
  if (!frame.mask.empty()) {
    frame.mask = frame.mask.clone();
    frame.mask.setTo(255, region);
  }
}

}  // namespace

const char* to_string(InterruptionKind kind) { return kNames[static_cast<int>(kind)]; }

bool parse_interruption_kind(const std::string& name, InterruptionKind* kind) {
  for (int i = 0; i < static_cast<int>(sizeof(kNames) / sizeof(kNames[0])); ++i)
    if (name == kNames[i]) {
      *kind = static_cast<InterruptionKind>(i);
      return true;
    }
  return false;
}

std::string InterruptionOptions::validate() const {
  std::ostringstream why;
  if (!(start_s >= 0.0))
    why << "interruption_start_s = " << start_s << " must be >= 0";
  else if (!(end_s > start_s))
    why << "interruption_end_s = " << end_s << " must be > interruption_start_s = " << start_s;
  else if (!(withdrawal_m > 0.0))
    why << "withdrawal_m = " << withdrawal_m << " must be > 0";
  else if (!(port_depth_m >= 0.0))
    why << "port_depth_m = " << port_depth_m << " must be >= 0";
  else if (!(smoke_density > 0.0 && smoke_density <= 1.0))
    why << "smoke_density = " << smoke_density << " must be in (0, 1]";
  else if (!(occlusion_fraction > 0.0 && occlusion_fraction <= 1.0))
    why << "occlusion_fraction = " << occlusion_fraction << " must be in (0, 1]";
  else if (!(low_rate_hz > 0.0))
    why << "low_rate_hz = " << low_rate_hz << " must be > 0";
  else if (!(reaim_deg > 0.0 && reaim_deg <= 60.0))
    why << "reaim_deg = " << reaim_deg << " must be in (0, 60]";
  else if (!(reaim_hold_s > 0.0))
    why << "reaim_hold_s = " << reaim_hold_s << " must be > 0";
  else if (!(reaim_back_s > 0.0))
    why << "reaim_back_s = " << reaim_back_s << " must be > 0";
  return why.str();
}

bool frame_delivered(const InterruptionOptions& o, std::uint64_t k, double t, double rate_hz) {
  if (!o.active(t)) return true;
  if (o.kind == InterruptionKind::kDroppedFrames) return false;
  if (o.kind != InterruptionKind::kLowRate) return true;
  const auto every = static_cast<std::uint64_t>(std::max(1.0, std::round(rate_hz / o.low_rate_hz)));
  const auto first = static_cast<std::uint64_t>(std::ceil(o.start_s * rate_hz - 1e-9));
  return (k - first) % every == 0;
}

double interruption_strength(const InterruptionOptions& o, double t, double ramp_s) {
  if (!o.active(t)) return 0.0;
  const double ramp = std::min(ramp_s, 0.5 * (o.end_s - o.start_s));
  if (ramp <= 0.0) return 1.0;
  return std::clamp(std::min(t - o.start_s, o.end_s - t) / ramp, 0.0, 1.0);
}

bool lens_blind(const InterruptionOptions& o, double t, double insertion_m) {
  return o.active(t) && (o.kind == InterruptionKind::kBlackout || o.kind == InterruptionKind::kElsewhere ||
                         (o.kind == InterruptionKind::kWithdrawal && insertion_m < o.port_depth_m));
}

void apply_interruption(const InterruptionOptions& o, double t, double insertion_m, std::uint64_t seed,
                        int instrument_label, Frame& frame) {
  if (!o.active(t) || frame.image.empty()) return;
  if (lens_blind(o, t, insertion_m)) {
    blackout(frame, seed, o.kind == InterruptionKind::kWithdrawal ? 3 : 5);
    return;
  }
  switch (o.kind) {
    case InterruptionKind::kSmoke: {
      const double density = o.smoke_density * interruption_strength(o, t, 0.5);
      frame.image = smoky(frame.image, density, t, seed);
      if (!frame.right.empty()) frame.right = smoky(frame.right, density, t, seed ^ 0x5bd1e995u);
      if (density > 0.5) clear_depth(frame);  // the depth camera's light scatters in thick smoke
      break;
    }
    case InterruptionKind::kOcclusion:
      occlude(frame, o.occlusion_fraction * interruption_strength(o, t, 0.3), t, instrument_label, seed);
      break;
    default:
      break;
  }
}

}  // namespace mspipe::synthetic
