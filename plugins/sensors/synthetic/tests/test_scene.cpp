#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <set>

#include "mspipe/payloads/surgical_labels.hpp"
#include "scene.hpp"

namespace mspipe::synthetic {
namespace {

// Ids 0-13 are the thesis's Table 7.1; the cholecystectomy datasets' structures follow (ids 14 on).
TEST(SurgicalLabels, FollowTable71) {
  const auto& table = surgical_labels();
  ASSERT_GE(table.size(), 14u);
  EXPECT_EQ(table[13].name, "urethra");  // the last of Table 7.1
  for (std::size_t i = 0; i < table.size(); ++i) EXPECT_EQ(table[i].id, static_cast<int>(i));
  EXPECT_EQ(surgical_label_id("background"), 0);
  EXPECT_EQ(table[0].colour_bgr, cv::Vec3b(0, 0, 0));  // black
  EXPECT_EQ(table[static_cast<std::size_t>(surgical_label_id("bladder"))].colour_bgr,
            cv::Vec3b(255, 0, 255));  // magenta
  EXPECT_EQ(table[static_cast<std::size_t>(surgical_label_id("instrument"))].colour_bgr, cv::Vec3b(0, 255, 0));
  for (const char* name : {"bladder", "prostate", "fat", "pelvic_floor", "ureter", "instrument"})
    EXPECT_GT(surgical_label_id(name), 0) << name;
  for (const auto& l : table) {
    if (l.id < 14) {
      EXPECT_NE(l.name, "liver") << "the prostatectomy scene has no liver";
    }
  }
  EXPECT_EQ(surgical_label_id("no_such_structure"), -1);
  std::set<std::string> names;
  std::set<int> colours;
  for (const auto& l : table) {
    names.insert(l.name);
    colours.insert(l.colour_bgr[0] << 16 | l.colour_bgr[1] << 8 | l.colour_bgr[2]);
  }
  EXPECT_EQ(names.size(), table.size());
  EXPECT_EQ(colours.size(), table.size());
}

TEST(Scene, MeshIsConsistentAndCarriesTheOrganLabels) {
  Scene scene{SceneOptions{}};
  const TriangleMesh& m = scene.mesh();
  EXPECT_TRUE(m.consistent());
  EXPECT_EQ(m.labels.size(), m.vertices.size());
  EXPECT_EQ(m.normals.size(), m.vertices.size());
  EXPECT_EQ(m.unit, "m");
  std::set<int> present(m.labels.begin(), m.labels.end());
  for (const char* name : {"background", "bladder", "prostate", "fat", "pelvic_floor", "ureter"})
    EXPECT_TRUE(present.count(surgical_label_id(name))) << name;
  for (std::size_t i = 0; i < m.vertices.size(); i += 97)
    EXPECT_NEAR(m.vertices[i].z(), scene.height(m.vertices[i].x(), m.vertices[i].y()), 1e-6);
}

// Least-squares fit of c0 + a sin(w t) + b cos(w t); returns the residual RMS and sets the amplitude and phase.
double fit_sine(const std::vector<double>& t, const std::vector<double>& y, double f, double& amplitude,
                double& phase) {
  Eigen::MatrixXd A(static_cast<Eigen::Index>(t.size()), 3);
  Eigen::VectorXd b(static_cast<Eigen::Index>(t.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    A(r, 0) = 1;
    A(r, 1) = std::sin(2 * M_PI * f * t[i]);
    A(r, 2) = std::cos(2 * M_PI * f * t[i]);
    b(r) = y[i];
  }
  const Eigen::Vector3d x = A.colPivHouseholderQr().solve(b);
  amplitude = std::hypot(x[1], x[2]);
  phase = std::atan2(x[2], x[1]);
  return std::sqrt((A * x - b).squaredNorm() / static_cast<double>(t.size()));
}

TEST(Scene, BreathingFollowsTheConfiguredSinusoid) {
  SceneOptions o;
  o.breathing.enabled = true;
  o.breathing.rate_hz = 0.3;
  o.breathing.amplitude_m = 0.005;
  o.breathing.direction = Eigen::Vector3d(1, 0, 2);
  o.breathing.phase_rad = 0.7;
  Scene scene(o);
  const Eigen::Vector3d dir = o.breathing.direction.normalized();
  const auto& rest = scene.mesh().vertices;
  // The most-moving vertex (abdomen) and one on the cavity wall.
  std::size_t centre = 0, wall = 0;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    if (scene.weights()[i] > scene.weights()[centre]) centre = i;
    if (std::abs(rest[i].x()) > 0.095 && std::abs(rest[i].y()) > 0.075) wall = i;
  }
  ASSERT_GT(scene.weights()[centre], 0.9f);
  EXPECT_EQ(scene.weights()[wall], 0.0f);

  std::vector<double> ts, along;
  std::vector<Eigen::Vector3f> v;
  for (int k = 0; k < 600; ++k) {  // 20 s at 30 Hz
    const double t = k / 30.0;
    scene.deform(t, 0.0, v);
    const Eigen::Vector3d d = (v[centre] - rest[centre]).cast<double>();
    ts.push_back(t);
    along.push_back(d.dot(dir));
    EXPECT_LT((d - d.dot(dir) * dir).norm(), 1e-7) << "motion off the breathing direction";
    EXPECT_LT((v[wall] - rest[wall]).norm(), 1e-9) << "the cavity wall moves";
  }
  const double w = scene.weights()[centre];
  double amplitude = 0, phase = 0;
  EXPECT_LT(fit_sine(ts, along, 0.3, amplitude, phase), 1e-7);
  EXPECT_NEAR(amplitude, w * 0.005, 1e-7);
  EXPECT_NEAR(phase, 0.7, 1e-4);
  // The frequency is the one that fits best over a grid of candidates.
  double best_f = 0, best_rms = 1e9;
  for (double f = 0.05; f <= 1.0; f += 0.001) {
    double a = 0, p = 0;
    const double rms = fit_sine(ts, along, f, a, p);
    if (rms < best_rms) best_rms = rms, best_f = f;
  }
  EXPECT_NEAR(best_f, 0.3, 0.0015);
}

TEST(Scene, BreathingOffByDefault) {
  Scene scene{SceneOptions{}};
  std::vector<Eigen::Vector3f> v;
  scene.deform(1.234, 0.0, v);
  for (std::size_t i = 0; i < v.size(); i += 13) EXPECT_EQ(v[i], scene.mesh().vertices[i]);
}

}  // namespace
}  // namespace mspipe::synthetic
