// The closed loop on the simulated arm: bladder pushing on the synthetic
// scene's apex (with its labelled mesh as the collision model), its resets in
// motion, and the catheter grasp with a scripted surgeon.
#include <gtest/gtest.h>

#include <cmath>

#include "mspipe/payloads/surgical_labels.hpp"
#include "scene.hpp"
#include "script.hpp"
#include "targets.hpp"
#include "task_loop.hpp"

#include "shipped_procedure.hpp"

using namespace mspipe;
using namespace mspipe::tasks;

namespace {

std::shared_ptr<const Procedure> load(const std::string& file) {
  return mspipe::tasks::testing::load_shipped_procedure(file);
}

const synthetic::Scene& scene() {
  static const synthetic::Scene s{synthetic::SceneOptions{}};
  return s;
}

Eigen::Vector3d bladder_apex() {
  return model_targets({{"bladder_apex", TargetRule::Kind::kHighest, {}, "bladder"}}, &scene().mesh(),
                       Eigen::Vector3d::UnitZ(), 1.0)[0]
      .position;
}

// Feeds a script to the loop at 30 Hz, with a registration observer on the
// scripted fitness and the script's targets as ground truth.
void run_script(TaskLoop& loop, const Script& script, double duration) {
  RegistrationObserver registration;
  TargetPoints truth;
  truth.points = script.targets;
  loop.set_groundtruth(truth);
  for (int i = 0; i <= static_cast<int>(duration * 30) && !loop.finished(); ++i) {
    const double t = i / 30.0;
    std::vector<TaskEvent> events = script.events_between(t, t + 1 / 30.0);
    const TargetPoints targets = script.targets_at(t);
    for (const auto& e : registration.observe(t, targets.fitness, std::nan(""))) events.push_back(e);
    if (script.object_name.empty()) {
      loop.input(t, events, &targets);
    } else {
      const TrackedObject object = script.object_at(t);
      loop.input(t, events, &targets, &object);
    }
  }
  loop.run_out();
}

Script bladder_script(const Eigen::Vector3d& apex) {
  Script s;
  s.targets = {{"bladder_apex", apex, true, "bladder"}};
  s.targets_from = 1.0;
  s.fitness = 0.9;
  return s;
}

TaskLoopOptions options(std::uint64_t seed = 1) {
  TaskLoopOptions o;
  o.robot.seed = seed;
  o.timeout = 120;
  return o;
}

const ReachRecord* reach(const TaskLoop& loop, const std::string& state) {
  const ReachRecord* r = nullptr;
  for (const auto& x : loop.reaches())
    if (x.state == state) r = &x;
  return r;
}

}  // namespace

TEST(TaskLoop, BladderPushingOnTheSyntheticApex) {
  auto p = load("bladder_pushing.yaml");
  ASSERT_TRUE(p);
  TaskLoop loop(p, options());
  loop.set_obstacles(std::make_shared<const CollisionModel>(CollisionModel::from_mesh(scene().mesh())));
  const Eigen::Vector3d apex = bladder_apex();
  run_script(loop, bladder_script(apex), 60);
  ASSERT_EQ(loop.outcome(), "success") << transitions_csv(loop.supervisor().log());
  EXPECT_EQ(loop.supervisor().current_name(), "bladder_pushing/push_bladder/done");
  // W0->W1, wait_for_target->push_bladder, S0->S1, S1->S2, S2->S3, S3->done.
  EXPECT_EQ(loop.supervisor().transition_count(), 6);
  EXPECT_EQ(loop.supervisor().reset_count(), 0);
  // The push ends 45 mm below the apex, within the arm's ~1 mm error.
  const ReachRecord* push = reach(loop, "bladder_pushing/push_bladder/S1");
  ASSERT_TRUE(push);
  EXPECT_TRUE(push->goal.isApprox(apex + Eigen::Vector3d(0, 0, -0.045), 1e-12));
  EXPECT_LT(push->groundtruth_error, 0.004);
  EXPECT_NEAR(push->groundtruth_error, push->error, 1e-12);  // exact targets: only the arm's error
  // Pushing into the bladder is allowed; nothing else is near the path.
  EXPECT_EQ(loop.stats().collision_warnings, 0);
  EXPECT_EQ(loop.stats().refusals, 0);
  EXPECT_LE(loop.stats().max_speed, 0.02 + 1e-9);
  // 45 mm (+- the arm's error) at 5 mm/s, then a 3 s hold.
  const auto& entries = loop.supervisor().first_entries();
  const double s1 = entries.at("bladder_pushing/push_bladder/S1");
  const double s2 = entries.at("bladder_pushing/push_bladder/S2");
  const double s3 = entries.at("bladder_pushing/push_bladder/S3");
  EXPECT_NEAR(s2 - s1, 9.0, 0.6);
  EXPECT_NEAR(s3 - s2, 3.0, 0.011);
}

TEST(TaskLoop, SameSeedSameRunOtherSeedOtherErrors) {
  auto p = load("bladder_pushing.yaml");
  ASSERT_TRUE(p);
  auto once = [&](std::uint64_t seed) {
    TaskLoop loop(p, options(seed));
    run_script(loop, bladder_script(bladder_apex()), 60);
    return std::make_pair(transitions_csv(loop.supervisor().log()), loop.robot().tip_world());
  };
  const auto a = once(3), b = once(3), c = once(4);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  EXPECT_GT((a.second - c.second).norm(), 1e-6);
}

TEST(TaskLoop, TrackingLostDuringThePushPausesThenResumes) {
  auto p = load("bladder_pushing.yaml");
  ASSERT_TRUE(p);
  TaskLoop loop(p, options());
  Script s = bladder_script(bladder_apex());
  // Lost from 8 to 9 s: during the push (S1 starts after about 5.5 s).
  s.events = Script::parse_events({"8 tracking_lost", "9 tracking_regained"});
  run_script(loop, s, 80);
  ASSERT_EQ(loop.outcome(), "success") << transitions_csv(loop.supervisor().log());
  EXPECT_EQ(loop.supervisor().reset_count(), 1);
  bool paused = false, resumed = false;
  for (const auto& r : loop.supervisor().log()) {
    paused |= r.kind == "reset" && r.from == "bladder_pushing/push_bladder/S1" &&
              r.to == "bladder_pushing/push_bladder/paused" && std::abs(r.time - 8.0) < 1e-9;
    resumed |= r.from == "bladder_pushing/push_bladder/paused" && r.to == "bladder_pushing/push_bladder/S0";
  }
  EXPECT_TRUE(paused);
  EXPECT_TRUE(resumed);
  // While paused the arm stood still.
  int still = 0;
  for (const RobotState& r : loop.take_states()) {
    if (r.timestamp <= 8.0 + 0.011 || r.timestamp >= 9.0) continue;
    EXPECT_EQ(r.speed, 0.0) << r.timestamp;
    ++still;
  }
  EXPECT_GT(still, 90);
}

TEST(TaskLoop, UnreachableApexAborts) {
  auto p = load("bladder_pushing.yaml");
  ASSERT_TRUE(p);
  TaskLoop loop(p, options());
  run_script(loop, bladder_script(Eigen::Vector3d(0.35, 0.0, 0.0)), 60);  // far outside the arm's cone
  EXPECT_EQ(loop.outcome(), "failure");
  EXPECT_EQ(loop.supervisor().current_name(), "bladder_pushing/abort/A1");
  EXPECT_GE(loop.stats().refusals, 1);
  bool refused = false;
  for (const auto& r : loop.supervisor().log())
    refused |= r.event == "target_not_reachable" && r.detail.find("outside") != std::string::npos;
  EXPECT_TRUE(refused);
}

TEST(TaskLoop, ApproachThroughAnotherOrganAborts) {
  auto p = load("bladder_pushing.yaml");
  ASSERT_TRUE(p);
  TaskLoop loop(p, options());
  loop.set_obstacles(std::make_shared<const CollisionModel>(CollisionModel::from_mesh(scene().mesh())));
  // A "bladder apex" placed on the prostate: the approach ends on an organ it may not touch.
  const Eigen::Vector3d on_prostate(0.012, -0.012, scene().height(0.012, -0.012));
  ASSERT_EQ(scene().label_at(0.012, -0.012), surgical_label_id("prostate"));
  run_script(loop, bladder_script(on_prostate), 60);
  EXPECT_EQ(loop.outcome(), "failure");
  EXPECT_EQ(loop.stats().collision_warnings, 1);
  EXPECT_LT(loop.stats().min_clearance, 0.005);
  bool aborted = false;
  for (const auto& r : loop.supervisor().log())
    aborted |= r.event == "collision_warning" && r.to == "bladder_pushing/abort/A0" && r.subject == "prostate";
  EXPECT_TRUE(aborted) << transitions_csv(loop.supervisor().log());
}

TEST(TaskLoop, CatheterGraspWithAScriptedSurgeon) {
  auto p = load("catheter_grasp.yaml");
  ASSERT_TRUE(p);
  TaskLoop loop(p, options());
  Script s;
  s.object_name = "catheter";
  // Seen from 1 s at (0, -10, 30) mm; the surgeon pulls it 20 mm up between 9 and 10 s.
  s.object_keyframes = {{0.0, Eigen::Vector3d(0, -0.01, 0.03)},
                        {9.0, Eigen::Vector3d(0, -0.01, 0.03)},
                        {10.0, Eigen::Vector3d(0, -0.01, 0.05)}};
  s.object_visible = {{1.0, 100.0}};
  run_script(loop, s, 40);
  ASSERT_EQ(loop.outcome(), "success") << transitions_csv(loop.supervisor().log());
  std::vector<std::string> path;
  for (const auto& r : loop.supervisor().log())
    if (r.kind == "transition" || r.kind == "start") path.push_back(r.to.substr(r.to.rfind('/') + 1));
  EXPECT_EQ(path, (std::vector<std::string>{"s1", "s2", "s3", "s4", "s5", "s6", "s7", "s8", "s9", "s10", "done"}));
  // The grasp happened after the surgeon's pull, and the arm carried the catheter up from 50 mm
  // until it had risen by lift (15 mm): the grasper then opened (s10) on the way to +20 mm.
  const double grasp = loop.supervisor().first_entries().at("bladder_neck_incision/grasp_catheter/s6");
  EXPECT_GT(grasp, 9.0);
  ASSERT_TRUE(loop.object());
  EXPECT_GT(loop.object()->position.z(), 0.05 + 0.015 - 0.002);
  EXPECT_LT(loop.object()->position.z(), 0.05 + 0.020 + 0.004);
  EXPECT_EQ(loop.robot().state().holding, "");  // released at s10
}
