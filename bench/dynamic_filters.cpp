// Time per frame of the dynamic-feature filters (plugins/slam/dynamic/) at
// ~1000 ORB features on the synthetic endoscope with two moving instruments,
// alone and combined as a tracker runs them (FeatureFilterStack), with their
// rejection rates against the renderer's ground truth; and the breathing-model
// fit at the sizes a SLAM map reaches.
//
//   mspipe_bench_filters [--frames N] [--repeats R]
//   MSPIPE_BENCH_ONLY=LABEL mspipe_bench_filters ...   (one configuration, e.g. under perf)
//
// Times are CPU time of the process (one OpenCV thread) and wall time.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>

#include "breathing/breathing_model.hpp"
#include "dynamic/filter_stack.hpp"
#include "mspipe/statistics.hpp"
#include "synthetic_filter_input.hpp"

using namespace mspipe;
using namespace mspipe::slam;

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The process's CPU time: the machine is shared, so wall time includes waits
// for a core (OpenCV runs single-threaded here, see main).
double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

struct Config {
  const char* label;
  std::vector<std::string> filters;
  std::string combination;
  std::vector<std::string> params = {};
};

}  // namespace

int main(int argc, char** argv) {
  int frames = 12, repeats = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::max(1, std::atoi(argv[i + 1]));
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::max(1, std::atoi(argv[i + 1]));
  }
  // One thread: per-frame cost without OpenCV's internal parallelism (a
  // pipeline runs its stages in parallel already).
  cv::setNumThreads(1);
  synthetic::SyntheticEndoscopeOptions so = synthetic::SyntheticEndoscopeOptions::ideal();
  so.instruments = 2;
  const synthetic::SyntheticEndoscope gen(so);

  const std::vector<Config> configs = {
      {"epipolar", {"epipolar"}, "union"},
      {"reprojection", {"reprojection"}, "union"},
      {"reprojection pose=pnp", {"reprojection"}, "union", {"reprojection.pose=pnp"}},
      {"reprojection pose=predicted", {"reprojection"}, "union", {"reprojection.pose=predicted"}},
      {"appearance", {"appearance"}, "union"},
      {"appearance pose=predicted", {"appearance"}, "union", {"appearance.pose=predicted"}},
      {"semantic", {"semantic"}, "union"},
      {"union semantic+epipolar", {"semantic", "epipolar"}, "union"},
      {"intersection semantic+reprojection", {"semantic", "reprojection"}, "intersection"},
      {"prior semantic+epipolar", {"semantic", "epipolar"}, "prior"},
      {"union of all four", {"epipolar", "reprojection", "appearance", "semantic"}, "union"},
      {"flow", {"flow"}, "union"},
      {"flow full scale, grid 12, window 15",
       {"flow"},
       "union",
       {"flow.image_scale=1", "flow.grid_step_px=12", "flow.window_px=15", "flow.pyramid_levels=3"}},
      {"flow grid 20", {"flow"}, "union", {"flow.grid_step_px=20"}},
      {"flow 1 pyramid level", {"flow"}, "union", {"flow.pyramid_levels=1"}},
      {"union semantic+flow", {"semantic", "flow"}, "union"},
  };

  for (int gap : {1, 10}) {
    // Inputs first (rendering and ground truth are not timed).
    std::vector<std::unique_ptr<testing::SyntheticPair>> pairs;
    std::vector<double> orb_ms;
    double features = 0;
    for (int f = 0; f < frames; ++f) {
      testing::SyntheticPairOptions po;
      po.frame = static_cast<std::uint64_t>(30 + 15 * f);
      po.gap = gap;
      po.references = {gap};
      pairs.push_back(testing::make_synthetic_pair(gen, po));
      features += static_cast<double>(pairs.back()->input.keypoints.size());
      // Reference: OpenCV ORB detection + description on the same image (the SLAM uses its own extractor).
      cv::Ptr<cv::ORB> orb = cv::ORB::create(1000);
      std::vector<cv::KeyPoint> kps;
      cv::Mat desc;
      const double c0 = cpu_ms();
      orb->detectAndCompute(pairs.back()->input.grey, cv::noArray(), kps, desc);
      orb_ms.push_back(cpu_ms() - c0);
    }
    std::printf(
        "\n== previous frame / map points / keyframe %d frame(s) back (%.0f ms), %d frames, %.0f features per "
        "frame; OpenCV ORB 1000 features: %.2f ms CPU median ==\n",
        gap, 1000.0 * gap / so.rate_hz, frames, features / frames, percentile(orb_ms, 0.5));
    // recall3: of the dynamic features with a previous match that moved more
    // than 3 px across their true epipolar line (what the epipolar test can see).
    std::printf("%-36s %9s %9s %9s %9s %9s %9s %9s\n", "filters", "cpu_ms", "cpu_p95", "wall_ms", "rejected", "recall",
                "false", "recall3");
    for (const Config& c : configs) {
      if (const char* only = std::getenv("MSPIPE_BENCH_ONLY"); only && std::string(c.label) != only) continue;
      FilterStackOptions o;
      o.filters = c.filters;
      o.combination = c.combination;
      o.filter_params = c.params;
      FeatureFilterStack stack(o);
      std::vector<double> times, cpu;
      int dyn = 0, dyn_hit = 0, stat = 0, stat_hit = 0;
      int across = 0, across_hit = 0;  // dynamic features moved > 3 px across their true epipolar line
      double rejected = 0;
      // Frames inner, repeats outer: consecutive calls never see the same
      // frame, as in a tracker (robust_pose() reuses its answer for an
      // identical input, which repeating a frame would time instead).
      for (int r = 0; r < repeats; ++r)
        for (const auto& pair : pairs) {
          std::vector<std::uint8_t> dynamic;
          FeatureFilterInput input = pair->input;  // given up to the stack, as the tracker does
          const auto t0 = std::chrono::steady_clock::now();
          const double c0 = cpu_ms();
          stack.classify(std::move(input), dynamic);
          cpu.push_back(cpu_ms() - c0);
          times.push_back(ms_since(t0));
          if (r + 1 < repeats) continue;
          const auto s = testing::rejection_stats(pair->truth, dynamic);
          dyn += s.dynamic;
          dyn_hit += s.dynamic_rejected;
          stat += s.statics;
          stat_hit += s.static_rejected;
          rejected += static_cast<double>(stack.last_rejected());
          for (std::size_t i = 0; i < pair->truth.size(); ++i)
            if (pair->truth[i] == testing::kDynamic && pair->input.has_previous[i] &&
                pair->epipolar_motion_px[i] > 3.0) {
              ++across;
              across_hit += dynamic[i] ? 1 : 0;
            }
        }
      std::printf("%-36s %9.2f %9.2f %9.2f %9.1f %8.1f%% %8.2f%% %8.1f%%\n", c.label, percentile(cpu, 0.5),
                  percentile(cpu, 0.95), percentile(times, 0.5), rejected / static_cast<double>(pairs.size()),
                  100.0 * dyn_hit / std::max(1, dyn), 100.0 * stat_hit / std::max(1, stat),
                  100.0 * across_hit / std::max(1, across));
    }
  }

  // The breathing model: tracks of N points over 300 frames (10 s at 30 Hz), 1 mm noise.
  std::printf("\n== breathing model fit (300 samples per track, 0.25 Hz, 1 mm noise) ==\n");
  std::printf("%-10s %9s %12s %12s\n", "points", "cpu_ms", "rate_error", "breathing");
  for (int n : {100, 500, 2000}) {
    BreathingTracks tracks;
    std::mt19937_64 rng(1);
    std::normal_distribution<double> noise(0.0, 0.001);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < n; ++i) {
      const double a = 0.004 * u(rng), phase = 0.3 * u(rng);
      for (int k = 0; k < 300; ++k) {
        const double t = k / 30.0;
        tracks[static_cast<std::uint64_t>(i)].add(
            t, Eigen::Vector3d(0.001 * i, 0, a * std::sin(2 * M_PI * 0.25 * t + phase)) +
                   Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      }
    }
    const double c0 = cpu_ms();
    const BreathingModel model = fit_breathing_model(tracks);
    const double ms = cpu_ms() - c0;
    std::printf("%-10d %9.1f %11.3f%% %12d\n", n, ms, 100.0 * std::abs(model.frequency_hz - 0.25) / 0.25,
                model.breathing_points);
  }
  return 0;
}
