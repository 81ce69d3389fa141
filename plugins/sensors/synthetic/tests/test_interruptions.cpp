// The view interruptions of the synthetic endoscope (issue 25): each does to
// the frames what it says, at the times it says, and leaves the ground truth
// and the kinematics alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "synthetic_endoscope.hpp"

namespace mspipe::synthetic {
namespace {

SyntheticEndoscopeOptions with(InterruptionKind kind) {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.width = 320;
  o.height = 240;
  o.instruments = 0;
  o.tof = false;
  o.gt_points = 0;
  o.interruption.kind = kind;
  o.interruption.start_s = 1.0;
  o.interruption.end_s = 3.0;
  return o;
}

cv::Scalar grey_stats(const cv::Mat& bgr, double* std_dev) {
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, sd;
  cv::meanStdDev(grey, mean, sd);
  *std_dev = sd[0];
  return mean;
}

TEST(Interruptions, BlackoutDarkensTheImageAndTheDepthButNotTheTruth) {
  SyntheticEndoscopeOptions o = with(InterruptionKind::kBlackout);
  const SyntheticEndoscope gen(o);
  const SyntheticEndoscope plain(with(InterruptionKind::kNone));
  double sd = 0.0;
  EXPECT_GT(grey_stats(gen.render(15).frame.image, &sd)[0], 40.0);  // 0.5 s: before
  const SyntheticSample s = gen.render(60);                         // 2 s: during
  EXPECT_LT(grey_stats(s.frame.image, &sd)[0], 8.0);
  EXPECT_LT(sd, 4.0);
  EXPECT_EQ(cv::countNonZero(s.frame.depth), 0);
  EXPECT_GT(cv::countNonZero(s.depth_truth), s.depth_truth.total() / 2);
  EXPECT_LT((s.groundtruth.T_world_camera.matrix() - plain.render(60).groundtruth.T_world_camera.matrix()).norm(),
            1e-12);
  EXPECT_GT(grey_stats(gen.render(95).frame.image, &sd)[0], 40.0);  // 3.17 s: back
  for (std::uint64_t k = 0; k < 120; ++k) EXPECT_TRUE(gen.delivered(k));
}

TEST(Interruptions, ElsewhereReaimsTheShaftWhileBlindThenTurnsBackInView) {
  SyntheticEndoscopeOptions o = with(InterruptionKind::kElsewhere);
  const SyntheticEndoscope gen(o);
  const SyntheticEndoscope plain(with(InterruptionKind::kNone));
  const InterruptionOptions& io = o.interruption;
  const double back_from = io.end_s + io.reaim_hold_s, back_at = back_from + io.reaim_back_s;
  const auto turned_deg = [&](double t) {
    // The angle between the shafts of the two scenes, about the RCM (the camera stays on its sphere).
    const Eigen::Vector3d a = gen.motion().shaft_direction(t), b = plain.motion().shaft_direction(t);
    return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
  };
  EXPECT_LT(turned_deg(0.5), 1e-9);
  EXPECT_NEAR(turned_deg(io.end_s), io.reaim_deg, 1e-6);  // back at another place
  EXPECT_NEAR(turned_deg(io.end_s + 0.5 * io.reaim_hold_s), io.reaim_deg, 1e-6);
  EXPECT_NEAR(turned_deg(0.5 * (io.start_s + io.end_s)), 0.5 * io.reaim_deg, 1e-6);  // half way (smoothstep)
  EXPECT_LT(turned_deg(back_at + 0.1), 1e-9);                                        // and on the old path again
  EXPECT_GT(turned_deg(back_from + 0.5 * io.reaim_back_s), 0.25 * io.reaim_deg);     // turning back in view
  EXPECT_NEAR(gen.motion().reaim_deg(io.end_s + 0.1), io.reaim_deg, 1e-12);
  // The tip stays at its distance from the RCM: a pivot, not a translation.
  const double t_mid = io.end_s + 0.2;
  EXPECT_NEAR((gen.groundtruth_pose_at(t_mid).translation() - gen.motion().rcm()).norm(),
              (plain.groundtruth_pose_at(t_mid).translation() - plain.motion().rcm()).norm(), 1e-12);
  double sd = 0.0;
  EXPECT_LT(grey_stats(gen.render(60).frame.image, &sd)[0], 8.0);  // 2 s: blind while it turns
  EXPECT_EQ(cv::countNonZero(gen.render(60).frame.depth), 0);
  const std::uint64_t k_back = static_cast<std::uint64_t>(std::ceil((io.end_s + 0.1) * o.rate_hz));
  EXPECT_GT(grey_stats(gen.render(k_back).frame.image, &sd)[0], 40.0);  // in view again, elsewhere
  // The arm reports the turn.
  EXPECT_LT(
      (gen.render(k_back).kinematics.T_world_camera.translation() - gen.groundtruth_pose(k_back).translation()).norm(),
      0.01);
}

TEST(Interruptions, WithdrawalPullsTheCameraBackAlongItsShaftAndOutOfTheBody) {
  SyntheticEndoscopeOptions o = with(InterruptionKind::kWithdrawal);
  const SyntheticEndoscope gen(o);
  const SyntheticEndoscope plain(with(InterruptionKind::kNone));
  for (double t : {0.5, 1.2, 2.0, 2.8, 3.5}) {
    const Eigen::Isometry3d a = gen.groundtruth_pose_at(t), b = plain.groundtruth_pose_at(t);
    const double pulled = gen.motion().withdrawal(t);
    // Same direction of view; the camera moved back along it by exactly the withdrawal.
    EXPECT_LT((a.linear() - b.linear()).norm(), 1e-12) << t;
    EXPECT_LT((a.translation() - (b.translation() - pulled * b.linear().col(2))).norm(), 1e-12) << t;
    if (t < 1.0 || t >= 3.0) {
      EXPECT_EQ(pulled, 0.0) << t;
    }
  }
  EXPECT_NEAR(gen.motion().withdrawal(2.0), o.interruption.withdrawal_m, 1e-12);
  EXPECT_LT(gen.motion().insertion(2.0), 0.0);  // out of the body
  double sd = 0.0;
  EXPECT_LT(grey_stats(gen.render(60).frame.image, &sd)[0], 8.0);   // inside the port: black
  EXPECT_GT(grey_stats(gen.render(33).frame.image, &sd)[0], 40.0);  // 1.1 s: pulled back a little, still inside
  // The arm reports the withdrawal: its kinematics follow the true pose.
  EXPECT_LT((gen.render(60).kinematics.T_world_camera.translation() - gen.groundtruth_pose(60).translation()).norm(),
            0.01);
}

TEST(Interruptions, SmokeWashesTheImageOut) {
  const SyntheticEndoscope gen(with(InterruptionKind::kSmoke));
  const SyntheticEndoscope plain(with(InterruptionKind::kNone));
  double sd_smoke = 0.0, sd_plain = 0.0;
  const double smoke = grey_stats(gen.render(60).frame.image, &sd_smoke)[0];
  const double clear = grey_stats(plain.render(60).frame.image, &sd_plain)[0];
  EXPECT_GT(smoke, clear + 40.0);
  // What is left of the tissue's texture: its local contrast (high-pass) falls by the density.
  const auto texture = [](const cv::Mat& bgr) {
    cv::Mat grey, blur, hp;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(grey, CV_32F);
    cv::GaussianBlur(grey, blur, cv::Size(), 3.0);
    cv::Scalar m, sd;
    cv::meanStdDev(grey - blur, m, sd);
    return sd[0];
  };
  EXPECT_LT(texture(gen.render(60).frame.image), 0.2 * texture(plain.render(60).frame.image));
  EXPECT_EQ(cv::countNonZero(gen.render(60).frame.depth), 0);  // thick smoke: no depth
  // It thickens and thins over half a second.
  EXPECT_LT(grey_stats(gen.render(31).frame.image, &sd_smoke)[0], smoke - 10.0);
}

TEST(Interruptions, AnInstrumentInFrontOfTheLensCoversTheAskedShareAndIsLabelled) {
  SyntheticEndoscopeOptions o = with(InterruptionKind::kOcclusion);
  o.interruption.occlusion_fraction = 0.85;
  const SyntheticEndoscope gen(o);
  const SyntheticSample s = gen.render(60);
  const double covered =
      static_cast<double>(cv::countNonZero(s.frame.mask)) / static_cast<double>(s.frame.mask.total());
  EXPECT_NEAR(covered, 0.85, 0.01);
  cv::Mat instrument = s.frame.labels == gen.instrument_label();
  EXPECT_EQ(cv::countNonZero(instrument & s.frame.mask), cv::countNonZero(s.frame.mask));
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(s.frame.depth, &lo, &hi, nullptr, nullptr, s.frame.mask);
  EXPECT_FLOAT_EQ(static_cast<float>(lo), 0.012f);
  EXPECT_FLOAT_EQ(static_cast<float>(hi), 0.012f);
  EXPECT_EQ(cv::countNonZero(gen.render(15).frame.mask), 0);  // before: nothing in front of the lens
}

TEST(Interruptions, DroppedFramesAndALowRateDropWholeFrames) {
  const SyntheticEndoscope dropped(with(InterruptionKind::kDroppedFrames));
  SyntheticEndoscopeOptions o = with(InterruptionKind::kLowRate);
  o.interruption.low_rate_hz = 1.5;
  const SyntheticEndoscope low(o);
  int dropped_delivered = 0, low_delivered = 0;
  for (std::uint64_t k = 0; k < 120; ++k) {
    const bool inside = k >= 30 && k < 90;
    if (!inside) {
      EXPECT_TRUE(dropped.delivered(k) && low.delivered(k)) << k;
      continue;
    }
    dropped_delivered += dropped.delivered(k) ? 1 : 0;
    low_delivered += low.delivered(k) ? 1 : 0;
    EXPECT_EQ(low.delivered(k), (k - 30) % 20 == 0) << k;  // 30 Hz / 1.5 Hz: one in 20
  }
  EXPECT_EQ(dropped_delivered, 0);
  EXPECT_EQ(low_delivered, 3);
}

TEST(Interruptions, BadOptionsAreRefusedNamingTheField) {
  SyntheticEndoscopeOptions o = with(InterruptionKind::kSmoke);
  o.interruption.end_s = 0.5;
  try {
    SyntheticEndoscope gen(o);
    ADD_FAILURE() << "an interruption ending before it starts was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("interruption_end_s = 0.5 must be > interruption_start_s = 1"),
              std::string::npos)
        << e.what();
  }
  InterruptionOptions io;
  io.smoke_density = 1.5;
  EXPECT_NE(io.validate().find("smoke_density = 1.5"), std::string::npos);
  InterruptionKind kind = InterruptionKind::kNone;
  EXPECT_TRUE(parse_interruption_kind("low_rate", &kind));
  EXPECT_EQ(kind, InterruptionKind::kLowRate);
  EXPECT_STREQ(to_string(kind), "low_rate");
  EXPECT_FALSE(parse_interruption_kind("fog", &kind));
}

}  // namespace
}  // namespace mspipe::synthetic
