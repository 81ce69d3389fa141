// Registration plausibility on the synthetic scene: the pre-operative model is
// the scene's mesh in its own frame, the map a noisy sparse sample of the
// surface the endoscope sees. The true registration passes every check; a
// registration moved by a known wrong transform fails the check it breaks.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "registration_checks.hpp"
#include "scene.hpp"

using namespace mspipe;
using namespace mspipe::tasks;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Fixture {
  Eigen::Isometry3d T_world_model;            // the truth
  std::vector<Eigen::Vector3d> model;         // model frame
  std::vector<Eigen::Vector3d> map;           // world
  Eigen::Vector3d apex_model;                 // the bladder's top, model frame
  Eigen::Vector3d viewpoint{0, -0.05, 0.16};  // the synthetic endoscope's position
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture out;
    const synthetic::Scene scene{synthetic::SceneOptions{}};
    // The model sits at an unknown turn about the vertical and a shift.
    Eigen::Isometry3d T_model_world = Eigen::Isometry3d::Identity();
    T_model_world.linear() = Eigen::AngleAxisd(145 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T_model_world.translation() = Eigen::Vector3d(0.012, -0.02, 0.003);
    out.T_world_model = T_model_world.inverse();
    const auto& mesh = scene.mesh();
    double top = -1;
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const int col = static_cast<int>(i) % scene.grid_columns(), row = static_cast<int>(i) / scene.grid_columns();
      const Eigen::Vector3d v = mesh.vertices[i].cast<double>();
      if (mesh.labels[i] == 9 && v.z() > top) {  // bladder
        top = v.z();
        out.apex_model = T_model_world * v;
      }
      if (col % 3 == 0 && row % 3 == 0) out.model.push_back(T_model_world * v);  // a 3.75 mm model
    }
    // The map: 500 points of the surface in the endoscope's view, 1 mm noise.
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> ux(-0.045, 0.045), uy(-0.035, 0.04);
    std::normal_distribution<double> noise(0.0, 0.001 / std::sqrt(3.0));
    for (int i = 0; i < 500; ++i) {
      const double x = ux(rng), y = uy(rng);
      out.map.emplace_back(x + noise(rng), y + noise(rng), scene.height(x, y) + noise(rng));
    }
    return out;
  }();
  return f;
}

RegistrationCheckOptions strict() {
  RegistrationCheckOptions o;
  o.min_fitness = 0.85;
  o.max_tilt_deg = 10;
  o.max_target_distance = 0.01;
  o.min_coverage = 0.6;
  o.max_disagreement = 0.01;
  return o;
}

RegistrationEvidence evidence(const Eigen::Isometry3d& T) {
  const Fixture& f = fixture();
  RegistrationEvidence e;
  e.T_world_model = T;
  e.fitness = 0.95;
  e.rmse = 0.0015;
  e.global = T;
  e.model = f.model;
  e.map = f.map;
  e.targets = {T * f.apex_model};
  e.viewpoint = f.viewpoint;
  return e;
}

// T applied after the truth, about the map's centre.
Eigen::Isometry3d about_centre(const Eigen::Isometry3d& wrong) {
  const Eigen::Vector3d c(0, 0, 0.02);
  return Eigen::Translation3d(c) * wrong * Eigen::Translation3d(-c) * fixture().T_world_model;
}

std::vector<std::string> failed(const RegistrationVerdict& v) {
  std::vector<std::string> out;
  for (const auto& c : v.checks)
    if (!c.passed) out.push_back(c.name);
  return out;
}

}  // namespace

TEST(RegistrationChecks, TheTrueRegistrationPassesEveryCheck) {
  const auto v = check_registration(evidence(fixture().T_world_model), strict());
  EXPECT_TRUE(v.passed()) << v.describe();
  // scene_motion needs the two camera paths (SceneMotion.* below); every other check is evaluated.
  for (const auto& c : v.checks)
    if (c.name != "scene_motion") {
      EXPECT_TRUE(c.evaluated) << c.name;
    }
  EXPECT_NEAR(v.find("tilt")->value, 0.0, 1e-6);
  EXPECT_GT(v.find("coverage")->value, 0.9) << v.describe();
  // The apex (0, 32, 29) mm lies inside the map's region: a map point within a few mm.
  EXPECT_LT(v.find("target_distance")->value, 0.006);
  EXPECT_NEAR(v.find("agreement")->value, 0.0, 1e-12);
}

TEST(RegistrationChecks, AWrongTurnAboutTheVerticalFailsCoverageAndTarget) {
  // The failure seen end to end: a wrong yaw (the true one plus 140 deg), model level.
  const Eigen::Isometry3d wrong(Eigen::AngleAxisd(140 * kDeg, Eigen::Vector3d::UnitZ()));
  const auto v = check_registration(evidence(about_centre(wrong)), strict());
  EXPECT_FALSE(v.passed());
  EXPECT_TRUE(v.find("tilt")->passed);
  EXPECT_FALSE(v.find("coverage")->passed) << v.describe();
  EXPECT_LT(v.find("coverage")->value, 0.6);
  EXPECT_FALSE(v.find("target_distance")->passed) << v.describe();
}

TEST(RegistrationChecks, ATiltFailsTheTiltCheckOnly) {
  const Eigen::Isometry3d tilted(Eigen::AngleAxisd(15 * kDeg, Eigen::Vector3d::UnitX()));
  const auto v = check_registration(evidence(about_centre(tilted)), strict());
  EXPECT_NEAR(v.find("tilt")->value, 15.0, 1e-6);
  EXPECT_FALSE(v.find("tilt")->passed);
  ASSERT_NE(v.first_failure(), nullptr);
  EXPECT_EQ(v.first_failure()->name, "tilt");
  // 5 deg is within the bound.
  const Eigen::Isometry3d slight(Eigen::AngleAxisd(5 * kDeg, Eigen::Vector3d::UnitY()));
  EXPECT_TRUE(check_registration(evidence(about_centre(slight)), strict()).find("tilt")->passed);
}

TEST(RegistrationChecks, AModelFloatingAboveTheMapFailsCoverage) {
  // 8 mm too high (the breathing bias seen end to end is 10-13 mm): the model's surface hides the map points.
  const Eigen::Isometry3d up(Eigen::Translation3d(0, 0, 0.008));
  const auto v = check_registration(evidence(about_centre(up)), strict());
  EXPECT_EQ(failed(v), std::vector<std::string>{"coverage"}) << v.describe();
  // 2 mm is within the depth tolerance.
  const Eigen::Isometry3d slight(Eigen::Translation3d(0, 0, 0.002));
  EXPECT_TRUE(check_registration(evidence(about_centre(slight)), strict()).passed());
}

TEST(RegistrationChecks, AShiftOutOfTheMapFailsTargetDistance) {
  // 30 mm towards the head moves the apex (y = 32 mm) beyond the map's edge (y = 40 mm).
  const Eigen::Isometry3d shifted(Eigen::Translation3d(0, 0.03, 0));
  const auto v = check_registration(evidence(about_centre(shifted)), strict());
  EXPECT_FALSE(v.find("target_distance")->passed) << v.describe();
  EXPECT_GT(v.find("target_distance")->value, 0.015);
}

TEST(RegistrationChecks, GlobalAndFineMustAgree) {
  RegistrationEvidence e = evidence(fixture().T_world_model);
  e.global = Eigen::Translation3d(0.015, 0, 0) * fixture().T_world_model;  // ICP slid 15 mm
  const auto v = check_registration(e, strict());
  EXPECT_EQ(failed(v), std::vector<std::string>{"agreement"});
  EXPECT_NEAR(v.find("agreement")->value, 0.015, 1e-9);
}

TEST(RegistrationChecks, FitnessAndRmseBounds) {
  RegistrationEvidence e = evidence(fixture().T_world_model);
  RegistrationCheckOptions o = strict();
  o.max_rmse = 0.001;
  EXPECT_EQ(failed(check_registration(e, o)), std::vector<std::string>{"rmse"});
  e.fitness = 0.8;
  o.max_rmse = 0.002;
  EXPECT_EQ(failed(check_registration(e, o)), std::vector<std::string>{"fitness"});
  e.fitness = std::nan("");
  EXPECT_FALSE(check_registration(e, o).passed());  // NaN fitness fails
  e.fitness = 0.9;
  e.rmse = std::nan("");
  EXPECT_TRUE(check_registration(e, o).passed());  // NaN RMSE passes
}

TEST(RegistrationChecks, MissingEvidenceLeavesChecksUnevaluated) {
  RegistrationEvidence e;
  e.T_world_model = Eigen::Isometry3d(Eigen::AngleAxisd(90 * kDeg, Eigen::Vector3d::UnitX()));
  e.fitness = 0.9;
  RegistrationCheckOptions o;  // defaults: no tilt prior
  const auto v = check_registration(e, o);
  EXPECT_TRUE(v.passed()) << v.describe();
  EXPECT_FALSE(v.find("tilt")->evaluated);
  EXPECT_FALSE(v.find("target_distance")->evaluated);
  EXPECT_FALSE(v.find("coverage")->evaluated);
  EXPECT_FALSE(v.find("agreement")->evaluated);
  EXPECT_EQ(v.describe(), "fitness 0.9 >= 0.5 ok");
}

TEST(RegistrationChecks, TheModelNowhereInTheFootprintHasNoCoverage) {
  const Fixture& f = fixture();
  const Eigen::Isometry3d far = Eigen::Translation3d(0.5, 0, 0) * f.T_world_model;
  EXPECT_EQ(footprint_coverage(far, f.model, f.map, f.viewpoint, 0.005, 0.006), 0.0);
  EXPECT_TRUE(std::isnan(footprint_coverage(far, {}, f.map, f.viewpoint, 0.005, 0.006)));
}

TEST(RegistrationChecks, ValidateNamesFieldValueAndBound) {
  RegistrationCheckOptions o;
  EXPECT_EQ(o.validate(), "");
  o.max_tilt_deg = 200;
  ASSERT_NE(o.validate(), "");
  EXPECT_NE(o.validate().find("max_tilt_deg"), std::string::npos);
  EXPECT_NE(o.validate().find("200"), std::string::npos);
  EXPECT_NE(o.validate().find("[0, 180]"), std::string::npos);
  o = {};
  o.min_coverage = -0.1;
  ASSERT_NE(o.validate(), "");
  EXPECT_NE(o.validate().find("min_coverage"), std::string::npos);
  o = {};
  o.coverage_cell = 0;
  ASSERT_NE(o.validate(), "");
  EXPECT_NE(o.validate().find("coverage_cell"), std::string::npos);
}

namespace mspipe::tasks {
namespace {

// A camera path at 30 Hz, the arm's measurement with 1 mm per-axis white noise, and a SLAM path that either
// follows the true path (rigid scene) or rides with breathing tissue (4 mm at 0.25 Hz along z).
std::pair<std::vector<std::pair<double, Eigen::Vector3d>>, std::vector<std::pair<double, Eigen::Vector3d>>>
scene_motion_paths(double breathing_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.001);
  std::vector<std::pair<double, Eigen::Vector3d>> slam, measured;
  for (int k = 0; k < 150; ++k) {
    const double t = k / 30.0;
    const Eigen::Vector3d truth(0.01 * t, -0.004 * t, 0.08 + 0.002 * std::sin(t));
    measured.emplace_back(t, truth + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    slam.emplace_back(t, truth - Eigen::Vector3d(0, 0, breathing_m * std::sin(2 * M_PI * 0.25 * t)));
  }
  return {slam, measured};
}

TEST(SceneMotion, ARigidSceneAgreesWithTheArmAndABreathingOneDoesNot) {
  const auto rigid = scene_motion_paths(0.0, 1);
  const auto breathing = scene_motion_paths(0.004, 1);
  const double still = scene_motion(rigid.first, rigid.second, 0.5);
  const double moving = scene_motion(breathing.first, breathing.second, 0.5);
  EXPECT_LT(still, 0.0004) << "the arm's 1 mm noise averages out over +-0.5 s";
  EXPECT_GT(moving, 0.0015) << "4 mm of breathing stays";
  RegistrationEvidence e;
  e.fitness = 0.9;
  e.slam_centres = breathing.first;
  e.measured_centres = breathing.second;
  RegistrationCheckOptions o;
  o.max_scene_motion = 0.001;
  const RegistrationVerdict v = check_registration(e, o);
  ASSERT_NE(v.first_failure(), nullptr);
  EXPECT_EQ(v.first_failure()->name, "scene_motion");
  e.slam_centres = rigid.first;
  e.measured_centres = rigid.second;
  EXPECT_TRUE(check_registration(e, o).passed());
}

TEST(SceneMotion, TooFewPairsLeaveItUnevaluated) {
  const auto rigid = scene_motion_paths(0.0, 2);
  std::vector<std::pair<double, Eigen::Vector3d>> few(rigid.first.begin(), rigid.first.begin() + 5);
  EXPECT_TRUE(std::isnan(scene_motion(few, rigid.second, 0.5)));
  RegistrationCheckOptions o;
  o.scene_motion_window_s = 0;
  EXPECT_NE(o.validate(), "");
}

}  // namespace
}  // namespace mspipe::tasks
