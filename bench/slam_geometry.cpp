// Timing of the SLAM geometry library on seeded synthetic problems of the
// sizes the SLAM meets: two-view initialisation (1000 matches), pose
// optimisation (300 observations), local bundle adjustment (10 keyframes,
// 2000 points) and a Sim(3) pose graph (100 vertices).
//
//   mspipe_bench_slam_geometry [repeats-scale]    (default 1; 0.2 for a quick run)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include "geometry/bundle_adjustment.hpp"
#include "geometry/two_view_initializer.hpp"
#include "geometry_scene.hpp"

namespace {

using namespace mspipe::slam;
using mspipe::slam::testing::make_pose;
using mspipe::slam::testing::project;
using mspipe::slam::testing::random_perturbation;
using mspipe::slam::testing::test_K;

struct Timing {
  double median_ms = 0, p95_ms = 0, cpu_median_ms = 0;
};

double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

/// Wall-clock median and p95, and the median CPU time of the process (all
/// threads): on a shared, loaded machine the CPU time is the steadier figure.
Timing time_ms(int repeats, const std::function<void()>& setup, const std::function<void()>& run) {
  std::vector<double> ms, cpu;
  for (int r = 0; r < repeats; ++r) {
    setup();
    const double cpu_start = process_cpu_ms();
    const auto start = std::chrono::steady_clock::now();
    run();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    cpu.push_back(process_cpu_ms() - cpu_start);
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu.begin(), cpu.end());
  return {ms[ms.size() / 2], ms[std::min(ms.size() - 1, static_cast<std::size_t>(0.95 * ms.size()))],
          cpu[cpu.size() / 2]};
}

void print(const char* name, const char* size, int repeats, const Timing& t, const char* note = "") {
  std::printf("%-26s %-38s %4d %9.2f %9.2f %9.2f  %s\n", name, size, repeats, t.median_ms, t.p95_ms, t.cpu_median_ms,
              note);
}

PinholeIntrinsics intrinsics() {
  const Eigen::Matrix3d K = test_K();
  return {K(0, 0), K(1, 1), K(0, 2), K(1, 2), K(0, 0) * 0.1};
}

Observation observe(std::mt19937& rng, const Eigen::Isometry3d& T_c_w, const Eigen::Vector3d& X, bool stereo) {
  std::normal_distribution<double> g(0, 0.5);
  Observation o;
  o.pixel = project(test_K(), T_c_w, X) + Eigen::Vector2d(g(rng), g(rng));
  if (stereo) o.right_u = o.pixel.x() - intrinsics().bf / (T_c_w * X).z() + g(rng);
  return o;
}

void bench_two_view(int repeats) {
  for (const bool planar : {false, true}) {
    std::mt19937 rng(1);
    const auto scene = mspipe::slam::testing::make_two_view_scene(
        rng, 1000, planar, make_pose({0.2, 1, 0.1}, 4.0, {-0.45, 0.05, 0.08}), 0.5, 0.2);
    TwoViewResult result;
    const Timing t = time_ms(
        repeats, [] {}, [&] { result = initialize_two_view(scene.x1, scene.x2, test_K(), TwoViewOptions{}); });
    char note[128];
    std::snprintf(note, sizeof note, "%s, %d triangulated", result.success ? "ok" : result.reason.c_str(),
                  result.num_triangulated);
    print(planar ? "two-view init (planar)" : "two-view init (general)", "1000 matches, 20% outliers, 200 iter",
          repeats, t, note);
  }
}

void bench_pose_optimization(int repeats) {
  std::mt19937 rng(2);
  const Eigen::Isometry3d T = make_pose({0.2, 1, -0.1}, 15.0, {0.2, 0.1, -0.3});
  std::vector<Eigen::Vector3d> points;
  std::vector<Observation> observations;
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 300; ++i) {
    points.push_back(mspipe::slam::testing::random_visible_point(rng, T, 1.5, 6.0));
    observations.push_back(observe(rng, T, points.back(), false));
    if (u(rng) < 0.1) observations.back().pixel += Eigen::Vector2d(30, -20);
  }
  const Eigen::Isometry3d start = random_perturbation(rng, 1.0, 0.03) * T;
  PoseOptimizationResult result;
  const Timing t = time_ms(
      repeats, [] {}, [&] { result = optimize_pose(start, points, observations, intrinsics()); });
  char note[64];
  std::snprintf(note, sizeof note, "%d inliers", result.num_inliers);
  print("pose optimisation", "300 mono obs, 10% outliers, 4x10 iter", repeats, t, note);
}

void bench_local_ba(int repeats, int threads) {
  std::mt19937 rng(3);
  constexpr int kKeyframes = 10, kPoints = 2000;
  std::vector<Eigen::Isometry3d> cameras;
  for (int c = 0; c < kKeyframes; ++c) cameras.push_back(make_pose({0, 1, 0}, -1.5 * c, {-0.1 * c, 0.02 * c, 0}));
  std::vector<Eigen::Vector3d> points;
  std::vector<Observation> observations;
  std::uniform_real_distribution<double> u(0, 1);
  while (static_cast<int>(points.size()) < kPoints) {
    const Eigen::Vector3d X = mspipe::slam::testing::random_visible_point(rng, cameras[kKeyframes / 2], 3.0, 8.0);
    std::vector<Observation> obs;
    for (int c = 0; c < kKeyframes; ++c) {
      if (!mspipe::slam::testing::in_image(project(test_K(), cameras[c], X)) || u(rng) < 0.4) continue;
      Observation o = observe(rng, cameras[c], X, false);
      o.camera = c;
      o.point = static_cast<int>(points.size());
      if (u(rng) < 0.02) o.pixel += Eigen::Vector2d(25, 10);
      obs.push_back(o);
    }
    if (obs.size() < 2) continue;
    points.push_back(X);
    observations.insert(observations.end(), obs.begin(), obs.end());
  }
  std::normal_distribution<double> g(0, 1);
  std::vector<Eigen::Isometry3d> starts;
  for (int c = 0; c < kKeyframes; ++c)
    starts.push_back(c < 2 ? cameras[c] : random_perturbation(rng, 0.3, 0.01) * cameras[c]);
  std::vector<Eigen::Vector3d> point_starts;
  for (const auto& X : points) point_starts.push_back(X + 0.02 * Eigen::Vector3d(g(rng), g(rng), g(rng)));

  std::unique_ptr<BundleAdjustment> ba;
  BundleAdjustmentReport report;
  BundleAdjustmentOptions options;
  options.num_threads = threads;
  const Timing t = time_ms(
      repeats,
      [&] {
        ba = std::make_unique<BundleAdjustment>(intrinsics());
        for (int c = 0; c < kKeyframes; ++c) ba->add_camera(starts[c], c < 2);
        for (const auto& X : point_starts) ba->add_point(X);
        for (const auto& o : observations) ba->add_observation(o);
      },
      [&] { report = ba->solve(options); });
  char size[64], note[96];
  std::snprintf(size, sizeof size, "10 KF (2 fixed), 2000 pts, %zu obs", observations.size());
  std::snprintf(note, sizeof note, "%d threads, %d iterations, %d outliers", threads, report.iterations,
                report.num_outliers);
  print("local BA", size, repeats, t, note);
  std::printf("   %s\n", report.summary.c_str());
}

void bench_pose_graph(int repeats) {
  constexpr int kVertices = 100;
  std::mt19937 rng(4);
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k < kVertices; ++k) {
    const double theta = 2 * EIGEN_PI * k / kVertices;
    truth.push_back(
        make_pose({0, 1, 0}, -mspipe::slam::testing::deg(theta), {3 * std::cos(theta), 0, 3 * std::sin(theta)})
            .inverse());
  }
  // Each vertex linked to its next 3 (covisibility), drifting odometry, one loop.
  std::vector<Sim3> vertices{Sim3::from_isometry(truth[0])};
  double scale = 1.0;
  for (int k = 0; k + 1 < kVertices; ++k) {
    Eigen::Isometry3d step = truth[k] * truth[k + 1].inverse() * random_perturbation(rng, 0.2, 0.005);
    step.translation() *= scale;
    scale *= 1.005;
    vertices.push_back(Sim3::from_isometry(step).inverse() * vertices.back());
  }
  std::unique_ptr<PoseGraph> graph;
  const Timing t = time_ms(
      repeats,
      [&] {
        graph = std::make_unique<PoseGraph>();
        for (int k = 0; k < kVertices; ++k) graph->add_vertex(vertices[k], k == 0);
        for (int k = 0; k < kVertices; ++k)
          for (int d = 1; d <= 3 && k + d < kVertices; ++d)
            graph->add_edge(k, k + d, vertices[k] * vertices[k + d].inverse());
        const Eigen::Isometry3d loop = truth[kVertices - 1] * truth[0].inverse();
        graph->add_edge(kVertices - 1, 0, {scale, loop.rotation(), scale * loop.translation()}, 10.0);
      },
      [&] { graph->optimize(); });
  double worst = 0;
  for (int k = 0; k < kVertices; ++k)
    worst = std::max(worst, (graph->vertex(k).inverse().t - truth[k].inverse().translation()).norm());
  char note[64];
  std::snprintf(note, sizeof note, "max centre error after %.3f m (of a 3 m circle)", worst);
  print("pose graph Sim(3)", "100 vertices, 298 edges, 20 iter", repeats, t, note);
}

}  // namespace

int main(int argc, char** argv) {
  const double scale = argc > 1 ? std::atof(argv[1]) : 1.0;
  const auto n = [scale](int repeats) { return std::max(3, static_cast<int>(repeats * scale)); };
  std::printf("%-26s %-38s %4s %9s %9s %9s\n", "operation", "size", "runs", "wall med", "wall p95", "cpu med");
  bench_two_view(n(30));
  bench_pose_optimization(n(200));
  bench_local_ba(n(10), 1);
  bench_local_ba(n(10), 2);
  bench_pose_graph(n(20));
  return 0;
}
