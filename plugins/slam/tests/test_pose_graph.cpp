// Pose graphs around a loop: odometry with drift (rotation and translation
// for SE(3), scale for Sim(3)) chained into the initial vertices, one loop
// edge from the truth, and the optimised trajectory against the truth.
#include <gtest/gtest.h>

#include <random>

#include "geometry/bundle_adjustment.hpp"
#include "geometry_scene.hpp"

namespace mspipe::slam {
namespace {

using testing::make_pose;
using testing::random_perturbation;

constexpr int kVertices = 40;

/// T_camera_world of a camera going round a circle of radius 2 in the x-z
/// plane, turning with it.
std::vector<Eigen::Isometry3d> circle() {
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < kVertices; ++k) {
    const double theta = 2 * EIGEN_PI * k / kVertices;
    const Eigen::Isometry3d T_w_c = make_pose({0, 1, 0}, -testing::deg(theta),
                                              {2 * std::cos(theta), 0.1 * std::sin(3 * theta), 2 * std::sin(theta)});
    poses.push_back(T_w_c.inverse());
  }
  return poses;
}

Eigen::Vector3d centre(const Sim3& S_c_w) { return S_c_w.inverse().t; }

double max_centre_error(const PoseGraph& graph, const std::vector<Eigen::Isometry3d>& truth) {
  double worst = 0;
  for (int k = 0; k < kVertices; ++k)
    worst = std::max(worst, (centre(graph.vertex(k)) - truth[k].inverse().translation()).norm());
  return worst;
}

struct Graph {
  std::vector<Sim3> vertices;
  std::vector<Sim3> odometry;  ///< S_k_k+1
  Sim3 loop;                   ///< S_last_0
};

/// Odometry perturbed by a systematic rotation and translation error (and
/// `scale_drift` per step: the step lengths of a monocular map grow by that
/// factor), chained from vertex 0; the loop edge relates the last vertex to
/// the first with the truth, at the local scale of the last one.
Graph drifting_graph(std::mt19937& rng, const std::vector<Eigen::Isometry3d>& truth, double scale_drift) {
  Graph g;
  const Eigen::Isometry3d bias = make_pose({0.2, 1, 0.1}, 0.3, {0.005, 0.0, 0.002});
  double local_scale = 1.0;
  g.vertices.push_back(Sim3::from_isometry(truth[0]));
  for (int k = 0; k + 1 < kVertices; ++k) {
    Eigen::Isometry3d step = truth[k] * truth[k + 1].inverse();  // T_k_k+1
    step = step * bias * random_perturbation(rng, 0.05, 0.001);
    step.translation() *= local_scale;
    local_scale *= scale_drift;
    const Sim3 S_k_next = Sim3::from_isometry(step);
    g.odometry.push_back(S_k_next);
    g.vertices.push_back(S_k_next.inverse() * g.vertices.back());  // S_j_w = S_i_j^-1 * S_i_w
  }
  // Local scale at the last vertex relative to the first one.
  const Eigen::Isometry3d T_last_0 = truth[kVertices - 1] * truth[0].inverse();
  g.loop = {local_scale / scale_drift, T_last_0.rotation(), (local_scale / scale_drift) * T_last_0.translation()};
  return g;
}

PoseGraph build(const Graph& g, bool sim3) {
  PoseGraph graph;
  for (std::size_t k = 0; k < g.vertices.size(); ++k) graph.add_vertex(g.vertices[k], k == 0);
  for (int k = 0; k + 1 < kVertices; ++k) graph.add_edge(k, k + 1, g.odometry[k]);
  Sim3 loop = g.loop;
  if (!sim3) loop.s = 1.0;  // SE(3): the loop measures no scale
  graph.add_edge(kVertices - 1, 0, loop, 10.0);
  return graph;
}

TEST(PoseGraph, Se3LoopCorrectsDrift) {
  std::mt19937 rng(51);
  const auto truth = circle();
  const Graph g = drifting_graph(rng, truth, 1.0);
  PoseGraph graph = build(g, false);
  const double before = max_centre_error(graph, truth);
  PoseGraphOptions options;
  options.sim3 = false;
  const double cost = graph.optimize(options);
  const double after = max_centre_error(graph, truth);
  EXPECT_GT(before, 0.3);  // the drift the loop must remove
  EXPECT_LT(after, 0.2 * before) << "before " << before << " after " << after << " cost " << cost;
  EXPECT_EQ(graph.vertex(0).t, g.vertices[0].t);                          // fixed
  for (int k = 0; k < kVertices; ++k) EXPECT_EQ(graph.vertex(k).s, 1.0);  // SE(3): scale held
}

TEST(PoseGraph, Sim3LoopCorrectsScaleDrift) {
  std::mt19937 rng(52);
  const auto truth = circle();
  const Graph g = drifting_graph(rng, truth, 1.01);  // 1 % longer steps each time: 47 % over the loop
  PoseGraph sim3_graph = build(g, true), se3_graph = build(g, false);
  const double before = max_centre_error(sim3_graph, truth);
  sim3_graph.optimize();
  PoseGraphOptions se3;
  se3.sim3 = false;
  se3_graph.optimize(se3);
  const double after_sim3 = max_centre_error(sim3_graph, truth), after_se3 = max_centre_error(se3_graph, truth);
  EXPECT_GT(before, 1.0);
  EXPECT_LT(after_sim3, 0.15 * before) << "before " << before << " sim3 " << after_sim3 << " se3 " << after_se3;
  EXPECT_LT(after_sim3, 0.5 * after_se3) << "an SE(3) graph cannot undo scale drift";
  // The last vertex maps the world into camera units inflated by the drift
  // (1.01^38 there): its scale takes that factor up.
  EXPECT_NEAR(sim3_graph.vertex(kVertices - 1).s, std::pow(1.01, kVertices - 2), 0.1);
}

TEST(PoseGraph, ConsistentGraphStaysAndBadEdgesThrow) {
  const auto truth = circle();
  PoseGraph graph;
  for (int k = 0; k < kVertices; ++k) graph.add_vertex(Sim3::from_isometry(truth[k]), k == 0);
  for (int k = 0; k + 1 < kVertices; ++k)
    graph.add_edge(k, k + 1, Sim3::from_isometry(truth[k] * truth[k + 1].inverse()));
  EXPECT_LT(graph.optimize(), 1e-20);
  EXPECT_LT(max_centre_error(graph, truth), 1e-9);
  EXPECT_THROW(graph.add_edge(0, kVertices, Sim3{}), std::invalid_argument);
  EXPECT_THROW(graph.add_edge(3, 3, Sim3{}), std::invalid_argument);
  EXPECT_THROW(graph.add_edge(0, 1, Sim3{}, 0.0), std::invalid_argument);
  Sim3 bad;
  bad.s = -1;
  EXPECT_THROW(graph.add_vertex(bad, false), std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::slam
