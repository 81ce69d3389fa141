// Perception -> triggers -> actions on the rendered catheter scene (the chain
// of pipelines/catheter_grasp_synthetic.yaml, without the framework): the
// template tracker (thesis Algorithm 1) on the synthetic catheter lands on the
// projection of its ground truth; the object observer turns the track into
// t2 (recognised), t3 (pulled up) and r1 (lost); the closed loop runs the
// catheter machine on it and grasps the catheter; a catheter hidden by the
// surgeon's tool resets the approach (r1: s3 -> s2) and the task still ends.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "object_error.hpp"
#include "observers.hpp"
#include "synthetic_endoscope.hpp"
#include "task_loop.hpp"
#include "template_tracker.hpp"

#include "shipped_procedure.hpp"

using namespace mspipe;
using namespace mspipe::tasks;

namespace {

std::shared_ptr<const Procedure> load(const std::string& file) {
  return mspipe::tasks::testing::load_shipped_procedure(file);
}

// The pipeline's scene with a quicker surgeon (grasp at 2 s, pull 3-4 s) so
// that 5 s of frames cover it: the arm is still approaching when the pull
// ends, and t3 is kept until the approach completes.
synthetic::SyntheticEndoscopeOptions scene_options(bool occlude) {
  synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
  o.instruments = 0;
  o.tof = false;
  o.gt_points = 0;
  o.motion.rcm = Eigen::Vector3d(0.025, -0.05, 0.16);
  o.motion.pivot_amplitude_deg = 1;
  o.motion.roll_amplitude_deg = 1;
  o.motion.insertion_amplitude_m = 0.002;
  o.catheter.enabled = true;
  synthetic::SurgeonScript& k = o.catheter.surgeon;
  k.approach_s = 0.5;
  k.grasp_s = 2.0;
  k.lift_s = 3.0;
  k.lift_duration_s = 1.0;
  if (occlude) {
    // Hidden from 1.2 s to 2.0 s, while the arm follows the catheter (s3 from 1 s); the approach follows.
    k.occlude_s = 0.6;
    k.approach_s = 2.1;
    k.grasp_s = 2.9;
  }
  return o;
}

constexpr int kFrames = 150;  // 5 s

struct Perception {
  std::vector<TrackedObject> objects;  // the tracked catheter, world
  std::vector<TrackedObject> truth;    // the generator's marked segment, world, with its pixel
  synthetic::SurgeonScript script;
};

// Renders the scene and tracks the marked segment: the template is cut from
// the first frame around the projection of its ground truth (28 x 70 px, as
// the pipeline's template_roi), the tracker's parameters are the pipeline's.
const Perception& perceive(bool occlude) {
  static std::map<bool, Perception> cache;
  auto it = cache.find(occlude);
  if (it != cache.end()) return it->second;
  Perception p;
  const synthetic::SyntheticEndoscope gen(scene_options(occlude));
  p.script = gen.options().catheter.surgeon;
  segmentation::TemplateTrackerOptions to;
  to.match_method = 5;  // TM_CCOEFF_NORMED
  to.match_threshold = 0.8;
  to.keep_threshold = 0.35;
  std::unique_ptr<segmentation::TemplateTracker> tracker;
  for (int k = 0; k < kFrames; ++k) {
    const synthetic::SyntheticSample s = gen.render(static_cast<std::uint64_t>(k));
    const Eigen::Isometry3d& T_wc = s.groundtruth.T_world_camera;
    TrackedObject truth;
    truth.timestamp = s.frame.timestamp;
    truth.name = "catheter";
    truth.valid = true;
    truth.position = s.catheter->T_world_marker.translation();
    truth.pixel = gen.camera().project(T_wc.inverse() * truth.position);
    if (!tracker) {
      const cv::Rect roi(static_cast<int>(std::lround(truth.pixel.x() - 13.5)),
                         static_cast<int>(std::lround(truth.pixel.y() - 34.5)), 28, 70);
      tracker = std::make_unique<segmentation::TemplateTracker>(s.frame.image(roi).clone(), to);
    }
    const segmentation::TemplateTrack t =
        tracker->update(s.frame.image, s.frame.depth, s.frame.camera, truth.timestamp);
    TrackedObject o;
    o.timestamp = truth.timestamp;
    o.name = "catheter";
    o.valid = t.tracked && t.has_position;
    if (o.valid) {
      o.position = T_wc * t.position;
      o.velocity = T_wc.linear() * t.velocity;
      o.pixel = Eigen::Vector2d(t.centre.x, t.centre.y);
    }
    p.objects.push_back(o);
    p.truth.push_back(truth);
  }
  return cache.emplace(occlude, std::move(p)).first->second;
}

TaskLoopOptions loop_options() {
  TaskLoopOptions o;
  o.robot.seed = 3;
  o.timeout = 40;
  return o;
}

std::unique_ptr<TaskLoop> run_loop(const Perception& p) {
  auto loop = std::make_unique<TaskLoop>(load("catheter_grasp.yaml"), loop_options());
  for (std::size_t i = 0; i < p.objects.size() && !loop->finished(); ++i) {
    loop->set_object_truth(p.truth[i].position);
    loop->input(p.objects[i].timestamp, {}, nullptr, &p.objects[i]);
  }
  loop->run_out();
  return loop;
}

const std::string A1 = "bladder_neck_incision/approach_catheter/";
const std::string A2 = "bladder_neck_incision/grasp_catheter/";

}  // namespace

// The tracked box centre stays on the projected axis point (the template was
// cut around it): median within 3 px; while the segment is pulled 21 mm nearer
// in 1 s it lags by up to 16 px. In 3-D the tracker sees the tube's near
// surface, one radius (2.5 mm) in front of its axis.
TEST(CatheterScene, TrackedTemplateLandsOnTheProjectedGroundTruth) {
  const Perception& p = perceive(false);
  std::vector<ObjectErrorSample> samples;
  for (std::size_t i = 0; i < p.objects.size(); ++i) samples.push_back(object_error(p.objects[i], p.truth[i]));
  const ObjectErrorSummary r = summarise(samples);
  EXPECT_EQ(r.tracked, kFrames);
  EXPECT_LT(r.pixel_median, 3.0);
  EXPECT_LT(r.pixel_max, 20.0);  // at the end of the 1 s pull (16 px measured)
  for (const auto& s : samples) {
    EXPECT_GT(s.error, 0.0020) << "t = " << s.time;
    EXPECT_LT(s.error, 0.0030) << "t = " << s.time;
  }
  EXPECT_LT(samples.front().pixel_error, 1.0);  // the template's own frame
}

// t2 after recognise_frames valid samples, t3 once during the surgeon's pull
// (15 mm of the marked segment's 21 mm rise), no loss.
TEST(CatheterScene, ObserverGivesRecognisedThenPulledUp) {
  const Perception& p = perceive(false);
  ObjectObserver observer;  // the defaults: 3 frames, 15 mm
  std::vector<TaskEvent> events;
  for (const TrackedObject& o : p.objects)
    for (const TaskEvent& e : observer.observe(o)) events.push_back(e);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].name, "object_recognised");
  EXPECT_NEAR(events[0].time, 2.0 / 30.0, 1e-9);
  EXPECT_EQ(events[1].name, "object_lifted");
  EXPECT_GT(events[1].time, p.script.lift_s);
  EXPECT_LT(events[1].time, p.script.lift_s + p.script.lift_duration_s);
}

// The surgeon's tool hovering over the marked segment loses the track (r1
// after lost_frames), and matching finds it again once the tool has left.
TEST(CatheterScene, HiddenCatheterIsLostThenRecognisedAgain) {
  const Perception& p = perceive(true);
  ObjectObserver observer;
  std::vector<TaskEvent> events;
  for (const TrackedObject& o : p.objects)
    for (const TaskEvent& e : observer.observe(o)) events.push_back(e);
  ASSERT_GE(events.size(), 3u);
  EXPECT_EQ(events[0].name, "object_recognised");
  EXPECT_EQ(events[1].name, "object_lost");
  const double hover_from = p.script.occlude_s + 0.6 * 0.5,
               hover_to = p.script.occlude_s + 0.6 + p.script.occlude_duration_s;
  EXPECT_GT(events[1].time, hover_from);
  EXPECT_LT(events[1].time, hover_to);
  EXPECT_EQ(events[2].name, "object_recognised");
  EXPECT_GT(events[2].time, events[1].time);
  EXPECT_LT(events[2].time, p.script.grasp_s);
}

// The whole machine on the scene: every trigger from its observer, in the
// order of Figs. 4.5-4.6, and a grasp on the catheter (2.5 mm: the tracked
// surface point is one radius off the axis; 1 mm arm error).
TEST(CatheterScene, ClosedLoopGraspsTheCatheterAfterThePull) {
  const Perception& p = perceive(false);
  const auto loop = run_loop(p);
  EXPECT_EQ(loop->outcome(), "success");
  std::vector<std::string> triggers;
  for (const TransitionRecord& r : loop->supervisor().log())
    if (r.kind == "transition") triggers.push_back(r.trigger);
  EXPECT_EQ(triggers, (std::vector<std::string>{"t1", "t2", "t4", "t4", "t3", "t5", "t6", "t7", "t3", "t5"}));
  ASSERT_EQ(loop->grasps().size(), 1u);
  const GraspRecord& g = loop->grasps().front();
  EXPECT_EQ(g.state, A2 + "s8");
  EXPECT_GT(g.time, p.script.lift_s + p.script.lift_duration_s);
  ASSERT_TRUE(g.has_truth);
  EXPECT_LT((g.tip - g.truth).norm(), 0.006);
  EXPECT_LT((g.observed - g.truth).norm(), 0.003);
}

// Reset path: the catheter lost while the arm follows it sends the approach
// back to "wait until recognised" (r1: s3 -> s2); recognised again, the task
// resumes and ends with the grasp.
TEST(CatheterScene, LostCatheterResetsTheApproachThenTheTaskEnds) {
  const Perception& p = perceive(true);
  const auto loop = run_loop(p);
  const auto& log = loop->supervisor().log();
  const auto reset = std::find_if(log.begin(), log.end(), [](const TransitionRecord& r) { return r.kind == "reset"; });
  ASSERT_NE(reset, log.end());
  EXPECT_EQ(reset->trigger, "r1");
  EXPECT_EQ(reset->from, A1 + "s3");
  EXPECT_EQ(reset->to, A1 + "s2");
  const auto back = std::find_if(reset, log.end(), [](const TransitionRecord& r) { return r.trigger == "t2"; });
  ASSERT_NE(back, log.end());
  EXPECT_EQ(back->to, A1 + "s3");
  EXPECT_EQ(loop->outcome(), "success");
  EXPECT_EQ(loop->grasps().size(), 1u);
}

TEST(ObjectError, KnownAnswers) {
  TrackedObject a, b;
  a.valid = b.valid = true;
  a.position = Eigen::Vector3d(0.001, 0.002, 0.0);
  b.position = Eigen::Vector3d(0.004, 0.006, 0.0);
  a.pixel = Eigen::Vector2d(10, 10);
  b.pixel = Eigen::Vector2d(13, 14);
  ObjectErrorSample s = object_error(a, b);
  EXPECT_TRUE(s.tracked);
  EXPECT_NEAR(s.error, 0.005, 1e-12);
  EXPECT_NEAR(s.pixel_error, 5.0, 1e-12);
  a.valid = false;
  EXPECT_FALSE(object_error(a, b).tracked);
  a.valid = true;
  a.frame = "camera";
  EXPECT_THROW(object_error(a, b), std::invalid_argument);
  a.frame = "world";
  a.pixel = Eigen::Vector2d::Constant(std::nan(""));
  EXPECT_TRUE(std::isnan(object_error(a, b).pixel_error));

  std::vector<ObjectErrorSample> v(4);
  v[0].tracked = true, v[0].error = 0.001, v[0].pixel_error = 1;
  v[1].tracked = true, v[1].error = 0.003, v[1].pixel_error = 3;
  v[2].tracked = true, v[2].error = 0.002;
  const ObjectErrorSummary r = summarise(v);
  EXPECT_EQ(r.samples, 4);
  EXPECT_EQ(r.tracked, 3);
  EXPECT_DOUBLE_EQ(r.tracked_fraction, 0.75);
  EXPECT_DOUBLE_EQ(r.median, 0.002);
  EXPECT_DOUBLE_EQ(r.mean, 0.002);
  EXPECT_DOUBLE_EQ(r.max, 0.003);
  EXPECT_DOUBLE_EQ(r.pixel_median, 2.0);
  EXPECT_DOUBLE_EQ(r.pixel_max, 3.0);
  EXPECT_TRUE(std::isnan(summarise({}).median));
}
