// The catheter option of the synthetic scene: its ground truth against the
// rendered image, the surgeon's scripted pull-up and release, labels and mask.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "catheter.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::synthetic {
namespace {

// The endoscope of pipelines/catheter_grasp_synthetic.yaml: aimed at the catheter, nearly still.
SyntheticEndoscopeOptions catheter_scene() {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.instruments = 0;
  o.tof = false;
  o.gt_points = 0;
  o.catheter.enabled = true;
  o.motion.rcm = Eigen::Vector3d(0.025, -0.05, 0.16);
  o.motion.pivot_amplitude_deg = 1;
  o.motion.roll_amplitude_deg = 1;
  o.motion.insertion_amplitude_m = 0.002;
  return o;
}

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Distance from p to the tube's axis at time t (sampled every 0.05 mm) and the arc length there.
std::pair<double, double> axis_distance(const Catheter& c, const Eigen::Vector3d& p, double t,
                                        const Eigen::Vector3d& breathing) {
  double best = 1e9, at = 0;
  const double length = c.options().length_m;
  for (double s = 0; s <= length + 1e-12; s += 0.00005) {
    const double d = (c.centre(s, t, breathing) - p).norm();
    if (d < best) best = d, at = s;
  }
  return {best, at};
}

}  // namespace

TEST(Catheter, OffByDefault) {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.instruments = 0;
  o.tof = false;
  const SyntheticEndoscope gen(o);
  EXPECT_FALSE(gen.catheter().has_value());
  const SyntheticSample s = gen.render(0);
  EXPECT_FALSE(s.catheter.has_value());
  EXPECT_EQ(cv::countNonZero(s.frame.labels == gen.catheter_label()), 0);
}

// Every pixel labelled catheter back-projects (through its depth) onto the
// tube's surface: at the radius from the ground-truth axis, at rest, held,
// lifting and lifted. The 16 facets lie up to r (1 - cos(pi / 16)) = 0.05 mm
// inside it; where the tube bends sharply (out of the tissue, over the vas
// deferens) its 0.5 mm rings stray up to 0.2 mm: 97 % within 0.08 mm.
TEST(Catheter, RenderedTubeLiesOnItsGroundTruthAxis) {
  SyntheticEndoscopeOptions o = catheter_scene();
  o.breathing.enabled = true;  // the catheter rides the tissue's breathing
  const SyntheticEndoscope gen(o);
  const Catheter& cat = *gen.catheter();
  const double r = cat.options().radius_m;
  for (std::uint64_t k : {0u, 150u, 270u, 320u}) {
    const SyntheticSample s = gen.render(k);
    const double t = gen.timestamp(k);
    const Eigen::Vector3d b = gen.scene().breathing_offset(t, gen.phase_noise(k));
    int pixels = 0, off = 0;
    for (int v = 0; v < s.frame.labels.rows; v += 2) {
      for (int u = 0; u < s.frame.labels.cols; u += 2) {
        if (s.frame.labels.at<std::uint8_t>(v, u) != gen.catheter_label()) continue;
        const float d = s.frame.depth.at<float>(v, u);
        ASSERT_GT(d, 0.f);
        const Eigen::Vector3d p = s.groundtruth.T_world_camera * gen.camera().unproject(u, v, d);
        const auto [dist, at] = axis_distance(cat, p, t, b);
        if (at > cat.options().length_m - 1e-4) continue;  // the flat cap of the free end
        const double e = dist - r;
        ++pixels;
        if (e < -8e-5 || e > 3e-5) ++off;
        ASSERT_GT(e, -2e-4) << "frame " << k << ", s = " << at;
        ASSERT_LT(e, 3e-5) << "frame " << k << ", s = " << at;
      }
    }
    EXPECT_GT(pixels, 300) << "frame " << k;
    EXPECT_LE(off, 3 * pixels / 100) << "frame " << k << ": " << off << " of " << pixels << " pixels off the surface";
    // The marked segment's centre is seen where its ground truth projects, at its depth minus at most the radius.
    ASSERT_TRUE(s.catheter.has_value());
    const Eigen::Vector3d pc = s.groundtruth.T_world_camera.inverse() * s.catheter->T_world_marker.translation();
    const Eigen::Vector2d uv = gen.camera().project(pc);
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    EXPECT_EQ(s.frame.labels.at<std::uint8_t>(v, u), gen.catheter_label()) << "frame " << k;
    EXPECT_EQ(s.frame.mask.at<std::uint8_t>(v, u), 0) << "the catheter is not an instrument";
    // Along the ray the near surface lies r / sin(ray, axis) before the axis.
    const double depth = s.frame.depth.at<float>(v, u);
    const Eigen::Vector3d axis =
        s.groundtruth.T_world_camera.linear().transpose() * s.catheter->T_world_marker.linear().col(0);
    const double sine = pc.normalized().cross(axis).norm();
    EXPECT_GT(depth, pc.z() - 1.05 * r / sine * pc.z() / pc.norm()) << "frame " << k;
    EXPECT_LT(depth, pc.z()) << "frame " << k;
  }
}

// The surgeon's script: still before the grasp, the tool's tip on the grasp
// point from the grasp on, the marked segment risen by lift * w(s_marker) at
// the end of the pull, monotonically.
TEST(Catheter, SurgeonGraspsThenPullsUpOnSchedule) {
  CatheterOptions o;
  o.enabled = true;
  const Scene scene{SceneOptions{}};
  const Catheter cat(o, scene);
  const SurgeonScript& k = o.surgeon;
  const Eigen::Vector3d none = Eigen::Vector3d::Zero();
  for (double t = 0; t < k.grasp_s - 0.35; t += 0.1) {
    const CatheterTruth g = cat.truth(t, none);
    EXPECT_FALSE(g.held) << t;
    EXPECT_NEAR(g.lift, 0.0, 1e-12) << t;
    EXPECT_GT((g.T_world_surgeon_tip.translation() - g.grasp_point).norm(), 0.0) << t;
  }
  const double expected = k.lift_m * smoothstep(0.0, o.grasp_at_m, o.marker_centre_m);
  double last = 0.0;
  for (double t = k.grasp_s; t < k.lift_s + k.lift_duration_s + 3; t += 0.05) {
    const CatheterTruth g = cat.truth(t, none);
    EXPECT_TRUE(g.held) << t;
    EXPECT_LT((g.T_world_surgeon_tip.translation() - g.grasp_point).norm(), 1e-12) << t;
    EXPECT_LT(g.jaw_opening, 0.05) << t;
    EXPECT_GE(g.lift, last - 1e-12) << t;
    last = g.lift;
    if (t < k.lift_s) {
      EXPECT_NEAR(g.lift, 0.0, 1e-12) << t;
    }
  }
  EXPECT_NEAR(cat.truth(k.lift_s + k.lift_duration_s, none).lift, expected, 1e-9);
  EXPECT_NEAR(cat.truth(k.lift_s + 0.5 * k.lift_duration_s, none).lift, 0.5 * expected, 1e-9);  // symmetric easing
  EXPECT_GT(expected, 0.02);  // the default pull raises the marked segment 21 mm
  // The velocity is the derivative of the position.
  const double t = k.lift_s + 0.7;
  const Eigen::Vector3d v = cat.truth(t, none).marker_velocity;
  const Eigen::Vector3d dp = (cat.truth(t + 1e-4, none).T_world_marker.translation() -
                              cat.truth(t - 1e-4, none).T_world_marker.translation()) /
                             2e-4;
  EXPECT_LT((v - dp).norm(), 1e-5);
  EXPECT_GT(v.z(), 0.005);
}

TEST(Catheter, ReleaseLetsItFallBackToRest) {
  CatheterOptions o;
  o.enabled = true;
  o.surgeon.release_s = 11.0;
  const Scene scene{SceneOptions{}};
  const Catheter cat(o, scene);
  const Eigen::Vector3d none = Eigen::Vector3d::Zero();
  const double up = cat.truth(10.99, none).lift;
  EXPECT_GT(up, 0.02);
  EXPECT_FALSE(cat.truth(11.0, none).held);
  EXPECT_NEAR(cat.truth(11.0 + 0.5 * o.surgeon.fall_s, none).lift, 0.75 * up, 1e-9);  // (1 - u^2)
  EXPECT_NEAR(cat.truth(11.0 + o.surgeon.fall_s, none).lift, 0.0, 1e-12);
  EXPECT_GT(cat.truth(11.5, none).jaw_opening, 0.3);
  // The tool goes back to its park position.
  const CatheterTruth late = cat.truth(14.0, none);
  const Eigen::Vector3d park = cat.truth(0.0, none).T_world_surgeon_tip.translation();
  EXPECT_LT((late.T_world_surgeon_tip.translation() - park).norm(), 1e-12);
}

// The surgeon's tool is an instrument: its pixels carry the instrument label
// and the mask, exactly; the catheter's carry the catheter label (Table 7.1) and no mask.
TEST(Catheter, LabelsAndMaskOfTheTubeAndTheTool) {
  const SyntheticEndoscope gen(catheter_scene());
  const SyntheticSample s = gen.render(285);  // 9.5 s: the tool pulls the catheter up, in view
  const cv::Mat instrument = s.frame.labels == gen.instrument_label();
  const cv::Mat catheter = s.frame.labels == gen.catheter_label();
  EXPECT_EQ(gen.catheter_label(), surgical_label_id("catheter"));
  EXPECT_GT(cv::countNonZero(instrument), 2000);
  EXPECT_GT(cv::countNonZero(catheter), 2000);
  EXPECT_EQ(cv::countNonZero(instrument != s.frame.mask), 0);
  EXPECT_EQ(cv::countNonZero(catheter & s.frame.mask), 0);
}

// With occlude_s the tool hovers between the camera and the marked segment.
TEST(Catheter, OcclusionHidesTheMarkedSegment) {
  SyntheticEndoscopeOptions o = catheter_scene();
  o.catheter.surgeon.occlude_s = 1.0;
  o.catheter.surgeon.approach_s = 2.5;
  const SyntheticEndoscope gen(o);
  auto hidden_fraction = [&](std::uint64_t k) {
    const SyntheticSample s = gen.render(k);
    const Eigen::Vector3d pc = s.groundtruth.T_world_camera.inverse() * s.catheter->T_world_marker.translation();
    const Eigen::Vector2d uv = gen.camera().project(pc);
    const cv::Rect box(static_cast<int>(uv.x()) - 8, static_cast<int>(uv.y()) - 20, 17, 41);
    return cv::countNonZero(s.frame.mask(box)) / static_cast<double>(box.area());
  };
  EXPECT_EQ(hidden_fraction(15), 0.0);   // 0.5 s: in view
  EXPECT_GT(hidden_fraction(60), 0.5);   // 2 s: hidden
  EXPECT_EQ(hidden_fraction(105), 0.0);  // 3.5 s: the tool is on its way to the grasp point
}

TEST(Catheter, InvalidOptionsNameTheField) {
  CatheterOptions o;
  o.surgeon.grasp_s = 1.2;
  ASSERT_NE(o.validate(), "");
  EXPECT_NE(o.validate().find("grasp_s = 1.2"), std::string::npos) << o.validate();
  o = CatheterOptions{};
  o.surgeon.release_s = 9;
  EXPECT_NE(o.validate().find("release_s = 9"), std::string::npos) << o.validate();
  o = CatheterOptions{};
  o.grasp_at_m = 0.05;
  EXPECT_NE(o.validate().find("grasp_at_m = 0.05"), std::string::npos) << o.validate();
  const Scene scene{SceneOptions{}};
  EXPECT_THROW(Catheter(o, scene), std::invalid_argument);
}

}  // namespace mspipe::synthetic
