// The shipped machines, driven by the observers they bind: every transition
// of the catheter approach/grasp (thesis Table 4.1, Figs. 4.5-4.6) and of
// bladder pushing (6.2.2) fired by its observer from observer input (robot
// states, tracked object samples, registrations, pose validity), and every
// reset returning to its state.
#include <gtest/gtest.h>

#include "observers.hpp"
#include "procedure.hpp"
#include "supervisor.hpp"

#include "shipped_procedure.hpp"

using namespace mspipe;
using namespace mspipe::tasks;

namespace {

std::shared_ptr<const Procedure> load(const std::string& file) {
  return mspipe::tasks::testing::load_shipped_procedure(file);
}

// Feeds the supervisor through the real observers, on a 30 Hz clock.
class Harness {
 public:
  explicit Harness(std::shared_ptr<const Procedure> p) : s(std::move(p)) { s.start(0.0); }

  std::string state() const { return s.current_name(); }
  // The last transition or reset (not the "end" line that follows the final one).
  const TransitionRecord& last() const {
    const auto& log = s.log();
    return log.back().kind == "end" && log.size() > 1 ? log[log.size() - 2] : log.back();
  }

  void tick(double dt = 1.0 / 30.0) {
    t += dt;
    s.advance(t);
  }
  void deliver(const std::vector<TaskEvent>& events) {
    for (const auto& e : events) s.handle(e);
  }
  RobotState robot(bool reached) {
    RobotState r;
    r.timestamp = t;
    r.command_sequence = s.entries();
    r.command_target = s.current_state().surgeme.target;
    r.has_goal = !r.command_target.empty();
    r.goal_world = Eigen::Vector3d(0.01, 0.02, 0.03);
    r.T_world_tool.translation() = r.goal_world + Eigen::Vector3d(0.0005, 0, 0);
    r.reached = reached;
    r.gripper = gripper;
    return r;
  }
  // The arm finishes the current command.
  void tool_reaches() {
    tick();
    deliver(tool.observe(robot(true)));
  }
  void robot_refuses(const std::string& why) {
    tick();
    RobotState r = robot(false);
    r.unreachable = true;
    r.unreachable_reason = why;
    deliver(tool.observe(r));
  }
  void robot_collides(const std::string& organ) {
    tick();
    RobotState r = robot(false);
    r.collision_warning = true;
    r.clearance = 0.002;
    r.nearest_structure = organ;
    deliver(tool.observe(r));
  }
  // The gripper moves to `to` over a few robot states.
  void gripper_to(double to) {
    for (int i = 0; i < 5; ++i) {
      gripper += (to - gripper) / (5 - i);
      tick();
      deliver(tool.observe(robot(false)));
    }
  }
  void catheter(const Eigen::Vector3d& p, bool valid = true, int frames = 1) {
    for (int i = 0; i < frames; ++i) {
      tick();
      TrackedObject o;
      o.timestamp = t;
      o.name = "catheter";
      o.valid = valid;
      o.position = p;
      const Eigen::Vector3d tip = tool_tip;
      deliver(object.observe(o, &tip));
    }
  }
  // The surgeon (or the arm) raises the catheter by `rise` over `frames` samples.
  void catheter_rises(Eigen::Vector3d& p, double rise, int frames) {
    for (int i = 0; i < frames; ++i) {
      p.z() += rise / frames;
      catheter(p);
    }
  }
  void pose(bool valid) {
    tick();
    deliver(tracking.observe(t, valid));
  }
  void registration(double fitness) {
    tick();
    deliver(registered.observe(t, fitness, 0.001));
  }
  void surgeon_reset() {
    tick();
    deliver({{"reset_by_surgeon", "", "console", t, ""}});
  }

  Supervisor s;
  ToolObserver tool;
  ObjectObserver object;
  TrackingObserver tracking;
  RegistrationObserver registered;
  double t = 0.0;
  double gripper = 0.0;
  Eigen::Vector3d tool_tip = Eigen::Vector3d(1, 1, 1);  // far from everything
};

void expect_transition(const Harness& h, const std::string& trigger, const std::string& event, const std::string& to) {
  EXPECT_EQ(h.state(), to);
  EXPECT_EQ(h.last().trigger, trigger) << "into " << to;
  EXPECT_EQ(h.last().event, event) << "into " << to;
  EXPECT_EQ(h.last().to, to);
}

const std::string A1 = "bladder_neck_incision/approach_catheter/";
const std::string A2 = "bladder_neck_incision/grasp_catheter/";

// Brings a catheter harness to `state` along the nominal path.
void catheter_to(Harness& h, const std::string& state, Eigen::Vector3d& cat) {
  if (h.state() == state) return;
  h.tool_reaches();  // t1
  if (h.state() == state) return;
  h.catheter(cat, true, 3);  // t2
  if (h.state() == state) return;
  h.tool_reaches();  // t4: at the follow point
  if (h.state() == state) return;
  h.tool_reaches();  // t4: at the approach point
  if (h.state() == state) return;
  h.catheter_rises(cat, 0.02, 10);  // t3: the surgeon pulls the catheter up
  if (h.state() == state) return;
  h.gripper_to(1.0);  // t5
  if (h.state() == state) return;
  h.tool_tip = cat;  // the arm reaches the catheter
  h.catheter(cat);   // t6
  if (h.state() == state) return;
  h.gripper_to(0.0);  // t7
  if (h.state() == state) return;
  FAIL() << "state " << state << " not on the nominal path";
}

}  // namespace

TEST(CatheterMachine, EveryTransitionFiredByItsObserver) {
  auto p = load("catheter_grasp.yaml");
  ASSERT_TRUE(p);
  Harness h(p);
  EXPECT_EQ(h.state(), A1 + "s1");
  Eigen::Vector3d cat(0.0, 0.0, 0.02);

  h.tool_reaches();
  expect_transition(h, "t1", "tool_at_target", A1 + "s2");
  h.catheter(cat, true, 2);
  EXPECT_EQ(h.state(), A1 + "s2");  // recognise_frames = 3
  h.catheter(cat, true, 1);
  expect_transition(h, "t2", "object_recognised", A1 + "s3");
  h.tool_reaches();
  expect_transition(h, "t4", "tool_at_target", A1 + "s4");
  h.tool_reaches();
  expect_transition(h, "t4", "tool_at_target", A1 + "s5");
  h.catheter_rises(cat, 0.010, 5);
  EXPECT_EQ(h.state(), A1 + "s5");  // 10 mm: not pulled up yet (lift 15 mm)
  h.catheter_rises(cat, 0.010, 5);
  expect_transition(h, "t3", "object_lifted", A2 + "s6");
  h.gripper_to(1.0);
  expect_transition(h, "t5", "gripper_open", A2 + "s7");
  h.catheter(cat, true, 10);  // the catheter rests: object_lifted re-arms
  h.tool_tip = cat + Eigen::Vector3d(0.002, 0, 0);
  h.catheter(cat);
  expect_transition(h, "t6", "object_at_tool", A2 + "s8");
  h.gripper_to(0.0);
  expect_transition(h, "t7", "gripper_closed", A2 + "s9");
  h.catheter_rises(cat, 0.016, 8);  // the arm pulls the held catheter up
  expect_transition(h, "t3", "object_lifted", A2 + "s10");
  h.gripper_to(1.0);
  expect_transition(h, "t5", "gripper_open", A2 + "done");
  EXPECT_EQ(h.s.outcome(), Outcome::kSuccess);
  EXPECT_EQ(h.s.transition_count(), 10);
  EXPECT_EQ(h.s.reset_count(), 0);
}

TEST(CatheterMachine, RecognisedBeforeTheArmIsSafeFiresOnArrival) {
  auto p = load("catheter_grasp.yaml");
  ASSERT_TRUE(p);
  Harness h(p);
  h.catheter(Eigen::Vector3d(0, 0, 0.02), true, 3);
  EXPECT_EQ(h.state(), A1 + "s1");
  h.tool_reaches();
  // t1 to s2, then the held recognition straight on to s3.
  EXPECT_EQ(h.state(), A1 + "s3");
  EXPECT_EQ(h.last().trigger, "t2");
  EXPECT_TRUE(h.last().held);
}

TEST(CatheterMachine, TrackingLostReturnsToWaiting) {
  auto p = load("catheter_grasp.yaml");
  ASSERT_TRUE(p);
  for (const std::string& from : {A1 + "s3", A1 + "s4", A1 + "s5", A2 + "s6", A2 + "s7"}) {
    Harness h(p);
    Eigen::Vector3d cat(0, 0, 0.02);
    if (from == A2 + "s6") h.gripper = 0.5;  // stays in s6: neither open nor closed
    catheter_to(h, from, cat);
    ASSERT_EQ(h.state(), from);
    h.catheter(cat, false, 5);  // lost_frames = 5
    expect_transition(h, "r1", "object_lost", A1 + "s2");
    EXPECT_EQ(h.last().kind, "reset");
    EXPECT_EQ(h.last().from, from);
  }
  // Once the grasper closes on the catheter the tracking loss does not reset.
  Harness h(p);
  Eigen::Vector3d cat(0, 0, 0.02);
  catheter_to(h, A2 + "s8", cat);
  ASSERT_EQ(h.state(), A2 + "s8");
  h.catheter(cat, false, 5);
  EXPECT_EQ(h.state(), A2 + "s8");
}

TEST(CatheterMachine, SurgeonResetRestartsTheApproach) {
  auto p = load("catheter_grasp.yaml");
  ASSERT_TRUE(p);
  for (const std::string& from : {A1 + "s2", A1 + "s4", A2 + "s7", A2 + "s9"}) {
    Harness h(p);
    Eigen::Vector3d cat(0, 0, 0.02);
    catheter_to(h, from, cat);
    ASSERT_EQ(h.state(), from);
    h.surgeon_reset();
    expect_transition(h, "r2", "reset_by_surgeon", A1 + "s1");
  }
}

TEST(CatheterMachine, UnreachableTargetReturnsToTheSafePosition) {
  auto p = load("catheter_grasp.yaml");
  ASSERT_TRUE(p);
  for (const std::string& from : {A1 + "s3", A1 + "s4", A2 + "s7", A2 + "s9"}) {
    Harness h(p);
    Eigen::Vector3d cat(0, 0, 0.02);
    catheter_to(h, from, cat);
    ASSERT_EQ(h.state(), from);
    h.robot_refuses("insertion 250 mm outside [20, 240] mm");
    expect_transition(h, "r3", "target_not_reachable", A1 + "s1");
    EXPECT_EQ(h.last().detail, "insertion 250 mm outside [20, 240] mm");
  }
}

const std::string P = "bladder_pushing/";

TEST(BladderMachine, EveryTransitionFiredByItsObserver) {
  auto p = load("bladder_pushing.yaml");
  ASSERT_TRUE(p);
  Harness h(p);
  EXPECT_EQ(h.state(), P + "wait_for_target/W0");
  h.tool_reaches();
  expect_transition(h, "at_target", "tool_at_target", P + "wait_for_target/W1");
  h.registration(0.3);
  EXPECT_EQ(h.state(), P + "wait_for_target/W1");  // below min_fitness
  h.registration(0.8);
  expect_transition(h, "registered", "target_registered", P + "push_bladder/S0");
  h.tool_reaches();
  expect_transition(h, "at_target", "tool_at_target", P + "push_bladder/S1");
  h.tool_reaches();
  expect_transition(h, "at_target", "tool_at_target", P + "push_bladder/S2");
  const double entered = h.t;
  while (h.t < entered + 2.9) h.tick();
  EXPECT_EQ(h.state(), P + "push_bladder/S2");
  while (h.t < entered + 3.05) h.tick();
  expect_transition(h, "held", "surgeme_elapsed", P + "push_bladder/S3");
  h.tool_reaches();
  expect_transition(h, "at_target", "tool_at_target", P + "push_bladder/done");
  EXPECT_EQ(h.s.outcome(), Outcome::kSuccess);
  EXPECT_EQ(h.s.transition_count(), 6);
}

TEST(BladderMachine, TrackingLostPausesAndResumesAtTheApproach) {
  auto p = load("bladder_pushing.yaml");
  ASSERT_TRUE(p);
  for (const std::string from : {"S0", "S1", "S2"}) {
    Harness h(p);
    h.tool_reaches();
    h.registration(0.9);
    if (std::string(from) != "S0") h.tool_reaches();
    if (std::string(from) == "S2") h.tool_reaches();
    ASSERT_EQ(h.state(), P + "push_bladder/" + from);
    h.pose(false);
    expect_transition(h, "tracking_lost", "tracking_lost", P + "push_bladder/paused");
    EXPECT_EQ(h.last().kind, "reset");
    h.pose(true);
    expect_transition(h, "tracking_back", "tracking_regained", P + "push_bladder/S0");
  }
  // Lost before the registration: S0 is entered and left at once.
  Harness h(p);
  h.tool_reaches();
  h.pose(false);
  h.registration(0.9);
  EXPECT_EQ(h.state(), P + "push_bladder/paused");
  EXPECT_TRUE(h.last().held);
}

TEST(BladderMachine, SurgeonResetRetreatsAndStartsAgain) {
  auto p = load("bladder_pushing.yaml");
  ASSERT_TRUE(p);
  Harness h(p);
  h.tool_reaches();
  h.registration(0.9);
  h.tool_reaches();
  ASSERT_EQ(h.state(), P + "push_bladder/S1");
  h.surgeon_reset();
  expect_transition(h, "surgeon_reset", "reset_by_surgeon", P + "retreat/R0");
  h.tool_reaches();
  // R1 completes the retreat: back to waiting, in W0.
  EXPECT_EQ(h.state(), P + "wait_for_target/W0");
  EXPECT_EQ(h.last().kind, "completion");
  h.tool_reaches();
  // The registration still holds: straight on to the approach.
  EXPECT_EQ(h.state(), P + "push_bladder/S0");
  EXPECT_TRUE(h.last().held);
}

TEST(BladderMachine, UnreachableOrCollidingApproachAborts) {
  auto p = load("bladder_pushing.yaml");
  ASSERT_TRUE(p);
  {
    Harness h(p);
    h.tool_reaches();
    h.registration(0.9);
    h.tool_reaches();
    ASSERT_EQ(h.state(), P + "push_bladder/S1");
    h.robot_refuses("the straight path to waypoint 1 leaves the workspace");
    expect_transition(h, "not_reachable", "target_not_reachable", P + "abort/A0");
    h.tool_reaches();
    EXPECT_EQ(h.state(), P + "abort/A1");
    EXPECT_EQ(h.s.outcome(), Outcome::kFailure);
  }
  {
    Harness h(p);
    h.tool_reaches();
    h.registration(0.9);
    ASSERT_EQ(h.state(), P + "push_bladder/S0");
    h.robot_collides("prostate");
    expect_transition(h, "collision", "collision_warning", P + "abort/A0");
    EXPECT_EQ(h.last().subject, "prostate");
  }
  {
    // Pushing into the bladder may come near it: a warning in S1 does not abort.
    Harness h(p);
    h.tool_reaches();
    h.registration(0.9);
    h.tool_reaches();
    h.robot_collides("fat");
    EXPECT_EQ(h.state(), P + "push_bladder/S1");
  }
}
