// The seeded displacement of the pre-operative model: reproducible, within its
// bounds, keeping the vertical (so the bladder apex stays the same vertex),
// and invertible back onto the synthetic scene.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "displacement.hpp"
#include "mspipe/error.hpp"
#include "scene.hpp"
#include "targets.hpp"

using namespace mspipe;
using namespace mspipe::tasks;

TEST(Displacement, SameSeedSameTransformOtherSeedOther) {
  DisplacementOptions o;
  o.seed = 7;
  const Eigen::Isometry3d a = seeded_displacement(o);
  const Eigen::Isometry3d b = seeded_displacement(o);
  EXPECT_TRUE(a.matrix().isApprox(b.matrix(), 0.0));
  o.seed = 8;
  EXPECT_FALSE(a.matrix().isApprox(seeded_displacement(o).matrix(), 1e-6));
}

TEST(Displacement, StaysWithinItsBoundsAndKeepsTheVertical) {
  DisplacementOptions o;
  o.max_yaw_deg = 40;
  o.min_translation_m = 0.01;
  o.max_translation_m = 0.02;
  double largest_yaw = 0;
  for (std::uint64_t s = 0; s < 200; ++s) {
    o.seed = s;
    const Eigen::Isometry3d T = seeded_displacement(o);
    EXPECT_NEAR((T.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
    const double yaw = std::atan2(T.linear()(1, 0), T.linear()(0, 0)) * 180.0 / M_PI;
    EXPECT_LE(std::abs(yaw), 40.0 + 1e-9);
    largest_yaw = std::max(largest_yaw, std::abs(yaw));
    EXPECT_GE(T.translation().norm(), 0.01 - 1e-12);
    EXPECT_LE(T.translation().norm(), 0.02 + 1e-12);
  }
  // The draws use the range: 200 uniform yaws reach past 36 degrees.
  EXPECT_GT(largest_yaw, 36.0);
}

TEST(Displacement, TiltTurnsTheVerticalByAtMostItsBound) {
  DisplacementOptions o;
  o.max_tilt_deg = 10;
  double largest = 0;
  for (std::uint64_t s = 0; s < 100; ++s) {
    o.seed = s;
    const Eigen::Vector3d up = seeded_displacement(o).linear() * Eigen::Vector3d::UnitZ();
    const double tilt = std::acos(std::min(1.0, up.z())) * 180.0 / M_PI;
    EXPECT_LE(tilt, 10.0 + 1e-9);
    largest = std::max(largest, tilt);
  }
  EXPECT_GT(largest, 8.0);
}

TEST(Displacement, MovedSceneKeepsItsBladderApexAndMovesBack) {
  const synthetic::Scene scene{synthetic::SceneOptions{}};
  TriangleMesh world = scene.mesh();
  world.unit = "m";
  DisplacementOptions o;
  o.seed = 3;
  const Eigen::Isometry3d T = seeded_displacement(o);
  // In millimetres too: the shift is converted to the mesh's unit.
  TriangleMesh world_mm = world;
  for (auto& v : world_mm.vertices) v *= 1000.f;
  world_mm.unit = "mm";
  const TriangleMesh model = displace_mesh(world, T, "model");
  const TriangleMesh model_mm = displace_mesh(world_mm, T, "model");
  ASSERT_EQ(model.vertices.size(), world.vertices.size());
  EXPECT_EQ(model.frame, "model");
  EXPECT_EQ(model.labels, world.labels);
  for (std::size_t i = 0; i < world.vertices.size(); i += 97) {
    const Eigen::Vector3d back = T.inverse() * model.vertices[i].cast<double>();
    EXPECT_LT((back - world.vertices[i].cast<double>()).norm(), 1e-6);
    EXPECT_LT((model_mm.vertices[i] * 1e-3f - model.vertices[i]).norm(), 1e-6);
    if (!world.normals.empty()) {
      EXPECT_LT((model.normals[i].cast<double>() - T.linear() * world.normals[i].cast<double>()).norm(), 1e-6);
    }
  }
  // The apex of the moved model, carried back by the true pose, is the scene's.
  const std::vector<TargetRule> rules{{"apex", TargetRule::Kind::kHighest, {}, "bladder"}};
  const Eigen::Vector3d truth = model_targets(rules, &world, Eigen::Vector3d::UnitZ(), 1.0)[0].position;
  const Eigen::Vector3d moved = model_targets(rules, &model, Eigen::Vector3d::UnitZ(), 1.0)[0].position;
  EXPECT_LT((T.inverse() * moved - truth).norm(), 1e-6);
  EXPECT_GT((moved - truth).norm(), 1e-3);  // it did move
}

TEST(Displacement, MeshInUnitConvertsVerticesOnly) {
  TriangleMesh m;
  m.unit = "m";
  m.vertices = {{0.1f, -0.02f, 0.03f}};
  m.normals = {{0.f, 0.f, 1.f}};
  const TriangleMesh mm = mesh_in_unit(m, "mm");
  EXPECT_EQ(mm.unit, "mm");
  EXPECT_LT((mm.vertices[0] - Eigen::Vector3f(100.f, -20.f, 30.f)).norm(), 1e-4f);
  EXPECT_EQ(mm.normals[0], m.normals[0]);
  // A transform in mm applied to the converted mesh lands where the metric one puts the metre mesh.
  const Eigen::Isometry3d T(Eigen::Translation3d(0.01, 0.02, -0.005));
  Eigen::Isometry3d T_mm = T;
  T_mm.translation() *= 1e3;
  EXPECT_LT(((T_mm * mm.vertices[0].cast<double>()) * 1e-3 - T * m.vertices[0].cast<double>()).norm(), 1e-7);
  const TriangleMesh back = mesh_in_unit(mm, "m");
  EXPECT_EQ(back.unit, "m");
  EXPECT_LT((back.vertices[0] - m.vertices[0]).norm(), 1e-7f);
}

TEST(Displacement, InvalidOptionsNameTheField) {
  DisplacementOptions o;
  EXPECT_EQ(o.validate(), "");
  o.max_yaw_deg = 200;
  EXPECT_NE(o.validate().find("max_yaw_deg = 200"), std::string::npos) << o.validate();
  o = DisplacementOptions{};
  o.min_translation_m = 0.05;
  EXPECT_NE(o.validate().find("max_translation_m"), std::string::npos) << o.validate();
  o = DisplacementOptions{};
  o.up = Eigen::Vector3d::Zero();
  EXPECT_THROW(seeded_displacement(o), ConfigError);
}
