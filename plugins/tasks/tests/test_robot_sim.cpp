// The simulated RCM arm: kinematics, the RCM constraint, reaching within the
// positioning noise, refusing what is out of reach, the speed bounds, the
// gripper, the frames and the clearance check.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "robot_sim.hpp"

using namespace mspipe;
using namespace mspipe::tasks;

namespace {

constexpr double kDeg = M_PI / 180.0;

SurgemeCommand move(std::uint64_t seq, std::vector<Eigen::Vector3d> waypoints, double speed = 0) {
  SurgemeCommand c;
  c.sequence = seq;
  c.surgeme = "move_to";
  c.target = "t";
  c.waypoints = std::move(waypoints);
  c.max_speed = speed;
  return c;
}

// Steps until the command is done (or a step limit).
int run(RobotSim& sim, int max_steps = 100000) {
  int n = 0;
  while (!sim.state().reached && n < max_steps) {
    sim.step();
    ++n;
  }
  return n;
}

// A reachable point below the default base (the RCM at world (0.06, 0, 0.15)).
Eigen::Vector3d random_reachable(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  return Eigen::Vector3d(0.06 + 0.05 * u(rng), 0.04 * u(rng), 0.05 + 0.04 * u(rng));
}

}  // namespace

TEST(RcmArm, ForwardAndInverseAgreeAndTheShaftPassesThroughTheRcm) {
  RcmArm arm;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 200; ++i) {
    const Joints q(60 * kDeg * u(rng), 45 * kDeg * u(rng), 0.13 + 0.1 * u(rng), 170 * kDeg * u(rng));
    const Eigen::Isometry3d T = RcmArm::forward(q);
    // The tip lies on the shaft's axis through the RCM (the base origin) at the insertion depth.
    EXPECT_LT((T.translation() - q[2] * T.linear().col(2)).norm(), 1e-12);
    EXPECT_NEAR(T.translation().norm(), q[2], 1e-12);
    EXPECT_TRUE(T.linear().isUnitary(1e-12));
    const auto back = arm.inverse(T.translation(), q[3]);
    ASSERT_TRUE(back);
    EXPECT_LT((*back - q).norm(), 1e-9);
  }
  // Zero joints: the shaft along base +z.
  EXPECT_TRUE(RcmArm::forward(Joints(0, 0, 0.1, 0)).translation().isApprox(Eigen::Vector3d(0, 0, 0.1)));
  std::string why;
  EXPECT_FALSE(arm.inverse(Eigen::Vector3d(0, 0, 0.25), 0, &why));
  EXPECT_EQ(why, "insertion 250.0 mm outside [20.0, 240.0] mm");
  EXPECT_FALSE(arm.inverse(Eigen::Vector3d(0.1, 0, 0.01), 0, &why));  // yaw 84 deg
  EXPECT_EQ(why.rfind("yaw 84.3 deg outside [-70.0, 70.0] deg", 0), 0u) << why;
  RcmArmLimits bad;
  bad.upper[1] = bad.lower[1];
  ASSERT_NE(bad.validate(), "");
  EXPECT_NE(bad.validate().find("pitch limits"), std::string::npos);
}

TEST(RobotSim, ReachesWaypointsWithinTheNoiseAndKeepsTheRcm) {
  RobotSimOptions o;
  o.position_noise = 0.001;
  o.seed = 11;
  RobotSim sim(o);
  std::mt19937 rng(5);
  double sum2 = 0, worst = 0;
  const int n = 60;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d goal = random_reachable(rng);
    sim.command(move(static_cast<std::uint64_t>(i + 1), {goal}));
    ASSERT_FALSE(sim.state().unreachable) << sim.state().unreachable_reason;
    run(sim);
    ASSERT_TRUE(sim.state().reached);
    const double e = (sim.tip_world() - goal).norm();
    sum2 += e * e;
    worst = std::max(worst, e);
    // The shaft still passes through the RCM, wherever the error put the tip.
    const Eigen::Isometry3d T = sim.state().T_base_tool;
    EXPECT_LT((T.translation() - T.translation().norm() * T.linear().col(2)).norm(), 1e-9);
    EXPECT_EQ(sim.state().goal_world, goal);
  }
  const double rms = std::sqrt(sum2 / n);
  // 3-D RMS of 1 mm: within the sampling spread of 60 draws.
  EXPECT_GT(rms, 0.0008);
  EXPECT_LT(rms, 0.0012);
  EXPECT_LT(worst, 0.004);
}

TEST(RobotSim, ExactWithoutNoiseAndThroughViaPoints) {
  RobotSimOptions o;
  o.position_noise = 0;
  RobotSim sim(o);
  const Eigen::Vector3d via(0.02, 0.03, 0.06), goal(0.05, 0.03, 0.02);
  sim.command(move(1, {via, goal}));
  // The tip goes through the via point within a step (it does not stop there).
  double nearest = 1;
  while (!sim.state().reached) {
    sim.step();
    nearest = std::min(nearest, (sim.tip_world() - via).norm());
  }
  EXPECT_LE(nearest, o.max_speed * o.dt);
  EXPECT_LT((sim.tip_world() - goal).norm(), 1e-9);
}

TEST(RobotSim, RefusesUnreachableWaypointsAndPaths) {
  RobotSimOptions o;
  RobotSim sim(o);
  const Eigen::Vector3d start = sim.tip_world();
  // Deeper than the insertion limit: 260 mm below the RCM.
  sim.command(move(1, {Eigen::Vector3d(0.06, 0, 0.15 - 0.26)}));
  EXPECT_TRUE(sim.state().unreachable);
  EXPECT_EQ(sim.state().unreachable_reason,
            "waypoint 1 at (60.0, 0.0, -110.0) mm (world): insertion 260.0 mm outside [20.0, 240.0] mm");
  for (int i = 0; i < 100; ++i) sim.step();
  EXPECT_LT((sim.tip_world() - start).norm(), 1e-12);  // it stays still
  EXPECT_FALSE(sim.state().reached);
  // Both ends reachable (yaw -+68 deg, 32 mm deep), but the straight line passes 12 mm below the RCM.
  const Eigen::Vector3d a(0.06 - 0.03, 0, 0.15 - 0.012), b(0.06 + 0.03, 0, 0.15 - 0.012);
  sim.command(move(2, {a}));
  ASSERT_FALSE(sim.state().unreachable) << sim.state().unreachable_reason;
  run(sim);
  sim.command(move(3, {b}));
  EXPECT_TRUE(sim.state().unreachable);
  EXPECT_NE(sim.state().unreachable_reason.find("the straight path to waypoint 1 leaves the workspace"),
            std::string::npos)
      << sim.state().unreachable_reason;
  // A later reachable command is accepted again.
  sim.command(move(4, {start}));
  EXPECT_FALSE(sim.state().unreachable);
}

TEST(RobotSim, RespectsCartesianAndJointSpeedBounds) {
  RobotSimOptions o;
  o.max_speed = 0.02;
  o.max_joint_speed = Joints(0.2, 0.2, 0.05, 1.0);  // angular bounds that bind near the RCM
  o.position_noise = 0.001;
  RobotSim sim(o);
  std::mt19937 rng(9);
  int limited_by_joints = 0;
  for (int i = 0; i < 10; ++i) {
    const double speed = i % 2 ? 0.005 : 0.0;  // every other command asks for 5 mm/s
    sim.command(move(static_cast<std::uint64_t>(i + 1), {random_reachable(rng)}, speed));
    ASSERT_FALSE(sim.state().unreachable);
    Joints q = sim.joints();
    Eigen::Vector3d p = sim.tip_world();
    int steps = 0;
    while (!sim.state().reached && steps++ < 100000) {
      sim.step();
      const double dp = (sim.tip_world() - p).norm();
      EXPECT_LE(dp, (speed > 0 ? speed : o.max_speed) * o.dt + 1e-12);
      const Joints dq = (sim.joints() - q).cwiseAbs();
      for (int j = 0; j < 4; ++j) EXPECT_LE(dq[j], o.max_joint_speed[j] * o.dt * (1 + 1e-9)) << joint_name(j);
      if (dp < 0.9 * o.max_speed * o.dt && speed == 0 && !sim.state().reached) ++limited_by_joints;
      EXPECT_NEAR(sim.state().speed, dp / o.dt, 1e-9);
      q = sim.joints();
      p = sim.tip_world();
    }
    EXPECT_TRUE(sim.state().reached);
  }
  EXPECT_GT(limited_by_joints, 0);  // the joint bounds did bind somewhere
}

TEST(RobotSim, GripperTakesItsTime) {
  RobotSimOptions o;
  o.gripper_time = 0.5;
  o.initial_gripper = 1.0;
  RobotSim sim(o);
  SurgemeCommand c;
  c.sequence = 1;
  c.surgeme = "close_gripper";
  c.gripper = GripperCommand::kClose;
  sim.command(c);
  EXPECT_FALSE(sim.state().reached);
  const int steps = run(sim);
  EXPECT_EQ(steps, 50);
  EXPECT_DOUBLE_EQ(sim.state().gripper, 0.0);
  EXPECT_FALSE(sim.state().has_goal);
}

TEST(RobotSim, FollowUpdatesKeepTheSequenceAndReAim) {
  RobotSimOptions o;
  o.position_noise = 0;
  RobotSim sim(o);
  const Eigen::Vector3d g1(0.05, 0.0, 0.06), g2(0.05, 0.02, 0.06);
  SurgemeCommand c = move(7, {g1});
  c.surgeme = "follow";
  sim.command(c);
  run(sim);
  EXPECT_LT((sim.tip_world() - g1).norm(), 1e-9);
  c.waypoints = {g2};
  sim.command(c);
  EXPECT_FALSE(sim.state().reached);
  EXPECT_EQ(sim.state().command_sequence, 7u);
  run(sim);
  EXPECT_LT((sim.tip_world() - g2).norm(), 1e-9);
}

TEST(RobotSim, SeedsAreReproducible) {
  auto final_tip = [](std::uint64_t seed) {
    RobotSimOptions o;
    o.seed = seed;
    RobotSim sim(o);
    sim.command(move(1, {Eigen::Vector3d(0.03, 0.01, 0.04)}));
    run(sim);
    return sim.tip_world();
  };
  EXPECT_EQ(final_tip(4), final_tip(4));
  EXPECT_GT((final_tip(4) - final_tip(5)).norm(), 1e-6);
}

TEST(RobotSim, FramesAndHandEye) {
  RobotSimOptions o;
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  base.translation() = Eigen::Vector3d(0.1, -0.2, 0.3);
  o.T_world_base = base;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0, 0.005, 0.01);
  o.T_tool_camera = X;
  RobotSim sim(o);
  const RobotState& s = sim.state();
  EXPECT_TRUE(s.T_world_tool.isApprox(base * RcmArm::forward(o.initial_joints), 1e-12));
  ASSERT_TRUE(sim.camera_pose());
  EXPECT_TRUE(sim.camera_pose()->isApprox(s.T_world_tool * X, 1e-12));
  // A goal given in the world is reached in the world.
  o.position_noise = 0;
  RobotSim exact(o);
  const Eigen::Vector3d goal = base * Eigen::Vector3d(0.01, -0.02, 0.08);
  exact.command(move(1, {goal}));
  run(exact);
  EXPECT_LT((exact.tip_world() - goal).norm(), 1e-9);
  RobotSimOptions bad;
  bad.dt = 0;
  EXPECT_EQ(bad.validate(), "dt must be in (0, 1] s, got 0");
}

TEST(RobotSim, ClearanceCheckAgainstTheModel) {
  // A horizontal 4x4 cm patch labelled "prostate" at world z = 0.03 below the
  // RCM, and a "bladder" patch beside it.
  TriangleMesh m;
  m.label_names = {"background", "bladder", "prostate"};
  auto patch = [&](double x0, double y0, std::uint16_t label) {
    const int base = static_cast<int>(m.vertices.size());
    for (double dy : {0.0, 0.04})
      for (double dx : {0.0, 0.04}) {
        m.vertices.emplace_back(static_cast<float>(x0 + dx), static_cast<float>(y0 + dy), 0.03f);
        m.labels.push_back(label);
      }
    m.triangles.emplace_back(base, base + 1, base + 3);
    m.triangles.emplace_back(base, base + 3, base + 2);
  };
  patch(0.04, -0.02, 2);   // prostate under the RCM (x 40-80 mm)
  patch(-0.02, -0.02, 1);  // bladder (x -20-20 mm)
  auto model = std::make_shared<const CollisionModel>(CollisionModel::from_mesh(m));
  RobotSimOptions o;
  o.position_noise = 0;  // exact distances
  o.clearance = 0.005;
  o.check_shaft = false;
  RobotSim sim(o);
  sim.set_obstacles(model);
  // Down to 3 mm above the prostate: a warning naming it.
  sim.command(move(1, {Eigen::Vector3d(0.06, 0, 0.033)}));
  EXPECT_TRUE(sim.state().collision_warning);
  EXPECT_EQ(sim.state().nearest_structure, "prostate");
  EXPECT_NEAR(sim.state().clearance, 0.003, 1e-6);
  EXPECT_FALSE(sim.state().unreachable);
  // To the bladder, which the command may touch: no warning.
  SurgemeCommand c = move(2, {Eigen::Vector3d(0.0, 0, 0.031)});
  c.contact_labels = {"bladder"};
  sim.command(c);
  EXPECT_FALSE(sim.state().collision_warning) << sim.state().nearest_structure;
  // Without the contact label the same path warns about the bladder.
  c.sequence = 3;
  c.contact_labels.clear();
  sim.command(c);
  EXPECT_TRUE(sim.state().collision_warning);
  EXPECT_EQ(sim.state().nearest_structure, "bladder");
  // stop_on_collision refuses it.
  o.stop_on_collision = true;
  RobotSim strict(o);
  strict.set_obstacles(model);
  strict.command(move(1, {Eigen::Vector3d(0.06, 0, 0.033)}));
  EXPECT_TRUE(strict.state().unreachable);
  EXPECT_EQ(strict.state().unreachable_reason, "the path passes 3.00 mm from prostate (clearance 5.00 mm)");
}
