// Observers emit each edge once, debounced as configured.
#include <gtest/gtest.h>

#include <cmath>

#include "object_adapter.hpp"
#include "observers.hpp"

using namespace mspipe;
using namespace mspipe::tasks;

namespace {
std::vector<std::string> names(const std::vector<TaskEvent>& events) {
  std::vector<std::string> out;
  for (const auto& e : events) out.push_back(e.name);
  return out;
}
using Names = std::vector<std::string>;
}  // namespace

TEST(RegistrationObserver, EdgesOnTheThresholds) {
  RegistrationObserverOptions o;
  o.min_fitness = 0.6;
  o.max_rmse = 2.0;
  RegistrationObserver r(o);
  EXPECT_EQ(names(r.observe(0, 0.5, 1.0)), Names{});
  EXPECT_EQ(names(r.observe(1, 0.7, 1.0)), Names{"target_registered"});
  EXPECT_EQ(names(r.observe(2, 0.9, 1.5)), Names{});
  EXPECT_EQ(names(r.observe(3, 0.9, 2.5)), Names{"registration_lost"});
  EXPECT_EQ(names(r.observe(4, std::nan(""), 1.0)), Names{});  // NaN fitness fails
  const auto e = r.observe(5, 0.8, std::nan(""));              // NaN RMSE passes
  ASSERT_EQ(names(e), Names{"target_registered"});
  EXPECT_DOUBLE_EQ(e[0].time, 5.0);
  o.min_fitness = 2;
  EXPECT_NE(o.validate(), "");
}

TEST(TrackingObserver, DebouncedLossAndRecovery) {
  TrackingObserverOptions o;
  o.lost_frames = 3;
  o.regained_frames = 2;
  TrackingObserver t(o);
  Names all;
  const bool valid[] = {true, false, false, true, false, false, false, false, true, false, true, true, true};
  for (int i = 0; i < 13; ++i)
    for (const auto& e : t.observe(i, valid[i])) all.push_back(std::to_string(i) + " " + e.name);
  EXPECT_EQ(all, (Names{"6 tracking_lost", "11 tracking_regained"}));
}

TEST(ObjectObserver, RecognisedLostAndLifted) {
  ObjectObserverOptions o;  // 3 frames to recognise, 5 to lose, lift 15 mm, rest 5 mm/s for 0.3 s
  ObjectObserver obs(o);
  std::vector<std::string> all;
  double t = 0;
  Eigen::Vector3d p(0.01, 0.0, 0.02);
  auto sample = [&](bool valid) {
    TrackedObject x;
    x.timestamp = t;
    x.name = "catheter";
    x.valid = valid;
    x.position = p;
    for (const auto& e : obs.observe(x)) {
      all.push_back(e.name);
      EXPECT_EQ(e.subject, "catheter");
    }
    t += 0.1;
  };
  sample(true);
  sample(false);  // the run of valid samples restarts
  sample(true);
  sample(true);
  EXPECT_TRUE(all.empty());
  sample(true);
  EXPECT_EQ(all, Names{"object_recognised"});
  // Dips 5 mm, then rises 16 mm above the dip: lifted at +15 mm above the lowest point.
  p.z() -= 0.005;
  sample(true);
  for (int i = 0; i < 4; ++i) {
    p.z() += 0.004;
    sample(true);
  }
  EXPECT_EQ(all, (Names{"object_recognised", "object_lifted"}));
  // Still rising: not lifted again until it has rested.
  for (int i = 0; i < 5; ++i) {
    p.z() += 0.004;
    sample(true);
  }
  EXPECT_EQ(all.size(), 2u);
  for (int i = 0; i < 5; ++i) sample(true);  // at rest for 0.4 s: re-armed
  for (int i = 0; i < 4; ++i) {
    p.z() += 0.004;
    sample(true);
  }
  EXPECT_EQ(all, (Names{"object_recognised", "object_lifted", "object_lifted"}));
  for (int i = 0; i < 4; ++i) sample(false);
  EXPECT_EQ(all.size(), 3u);
  sample(false);
  EXPECT_EQ(all.back(), "object_lost");
}

TEST(ObjectObserver, AtToolWithHysteresis) {
  ObjectObserverOptions o;
  o.recognise_frames = 1;
  o.grasp_reach = 0.004;
  ObjectObserver obs(o);
  TrackedObject x;
  x.name = "catheter";
  x.valid = true;
  x.position = Eigen::Vector3d(0, 0, 0.02);
  Names all;
  for (double d : {0.010, 0.005, 0.0035, 0.005, 0.0059, 0.0061, 0.002}) {
    const Eigen::Vector3d tip = x.position + Eigen::Vector3d(d, 0, 0);
    for (const auto& e : obs.observe(x, &tip)) all.push_back(e.name);
    x.timestamp += 0.1;
  }
  EXPECT_EQ(all, (Names{"object_recognised", "object_at_tool", "object_left_tool", "object_at_tool"}));
}

TEST(ToolObserver, OncePerCommandAndGripperEdges) {
  ToolObserver obs;  // tolerance 3 mm
  RobotState s;
  s.command_sequence = 1;
  s.command_target = "safe_position";
  s.has_goal = true;
  s.goal_world = Eigen::Vector3d(0, 0, 0.1);
  s.T_world_tool.translation() = Eigen::Vector3d(0.004, 0, 0.1);
  s.gripper = 1.0;
  EXPECT_EQ(names(obs.observe(s)), Names{"gripper_open"});
  s.reached = true;
  EXPECT_EQ(names(obs.observe(s)), Names{});  // reached, but 4 mm from the goal
  s.T_world_tool.translation() = Eigen::Vector3d(0.001, 0.001, 0.1);
  const auto e = obs.observe(s);
  ASSERT_EQ(names(e), Names{"tool_at_target"});
  EXPECT_EQ(e[0].subject, "safe_position");
  EXPECT_EQ(e[0].detail, "distance 1.41 mm");
  EXPECT_EQ(names(obs.observe(s)), Names{});  // once per command
  s.command_sequence = 2;
  s.reached = false;
  s.unreachable = true;
  s.unreachable_reason = "yaw 80 deg outside [-70, 70] deg";
  s.collision_warning = true;
  s.nearest_structure = "prostate";
  s.clearance = 0.002;
  EXPECT_EQ(names(obs.observe(s)), (Names{"target_not_reachable", "collision_warning"}));
  EXPECT_EQ(names(obs.observe(s)), Names{});
  s.gripper = 0.5;
  EXPECT_EQ(names(obs.observe(s)), Names{});
  s.gripper = 0.02;
  EXPECT_EQ(names(obs.observe(s)), Names{"gripper_closed"});
  s.gripper = 0.5;
  EXPECT_EQ(names(obs.observe(s)), Names{});
  s.gripper = 0.0;
  EXPECT_EQ(names(obs.observe(s)), Names{});  // closed again without having opened
  s.gripper = 1.0;
  EXPECT_EQ(names(obs.observe(s)), Names{"gripper_open"});
}

TEST(ObjectFromMetrics, TrackerNumbersBecomeATrackedObject) {
  Metrics m;
  m.timestamp = 2.5;
  const double nan = std::nan("");
  m.values = {{"tracked", 1.0}, {"u", 320.0}, {"v", 240.0}, {"score", 0.93}, {"x", 0.01},
              {"y", -0.02},     {"z", 0.08},  {"vx", nan},  {"vy", nan},     {"vz", nan}};
  TrackedObject o = object_from_metrics(m, "catheter", "camera");
  EXPECT_TRUE(o.valid);
  EXPECT_EQ(o.name, "catheter");
  EXPECT_EQ(o.frame, "camera");
  EXPECT_DOUBLE_EQ(o.timestamp, 2.5);
  EXPECT_TRUE(o.position.isApprox(Eigen::Vector3d(0.01, -0.02, 0.08)));
  EXPECT_EQ(o.velocity, Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(o.confidence, 0.93);
  EXPECT_EQ(o.pixel, Eigen::Vector2d(320, 240));
  m.values[0].second = 0.0;  // not tracked
  EXPECT_FALSE(object_from_metrics(m, "catheter", "camera").valid);
  m.values[0].second = 1.0;
  m.values[6].second = nan;  // tracked, but no depth
  EXPECT_FALSE(object_from_metrics(m, "catheter", "camera").valid);
}
