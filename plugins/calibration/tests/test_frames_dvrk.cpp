// The dVRK simulation: deterministic, exact without noise, Tsai within the
// bounds its input noise allows, and the methods rank as in the thesis over
// several seeds.
#include <gtest/gtest.h>

#include "dvrk_simulation.hpp"

namespace mspipe::calibration {
namespace {

TEST(FramesDvrkSimulation, RunsDeterministicallyAndPrintsTheTables) {
  DvrkSimulationOptions o;
  o.seed = 7;
  const DvrkSimulationResult a = simulate_dvrk(o), b = simulate_dvrk(o);
  std::printf("%s", a.tables().c_str());
  ASSERT_EQ(a.methods.size(), 3u);
  for (const auto& name : dvrk_methods()) {
    const auto& m = a.methods.at(name);
    EXPECT_EQ(m.grasping.count, 9 * 10 * 2);
    EXPECT_EQ(m.dual_arm.size(), 4u);
    EXPECT_DOUBLE_EQ(m.grasping.mean, b.methods.at(name).grasping.mean);
    EXPECT_DOUBLE_EQ(m.ecm_handeye_translation_mm, b.methods.at(name).ecm_handeye_translation_mm);
    EXPECT_GT(m.spiral.mean, 0.0);
  }
}

// Without any noise every method recovers the truth: this pins the frame
// composition and calibrateHandEye's convention (a wrong inversion would not be 0).
TEST(FramesDvrkSimulation, NoiselessInputsGiveTheTruth) {
  DvrkSimulationOptions o;
  o.robot_noise_mm = o.robot_rotation_noise_deg = o.repeatability_mm = o.depth_noise = o.pixel_noise_px = 0;
  const DvrkSimulationResult r = simulate_dvrk(o);
  for (const auto& name : dvrk_methods()) {
    SCOPED_TRACE(name);
    const auto& m = r.methods.at(name);
    EXPECT_LT(m.ecm_handeye_rotation_deg, 1e-6);
    EXPECT_LT(m.ecm_handeye_translation_mm, 1e-6);
    EXPECT_LT(m.psm1_base_translation_mm, 1e-6);
    EXPECT_LT(m.grasping.max, 1e-6);
    EXPECT_LT(m.dual_arm.at(40).max, 1e-6);
    EXPECT_LT(m.spiral.max, 1e-6);
  }
}

TEST(FramesDvrkSimulation, TsaiIsWithinTheBoundsOfItsInputNoise) {
  DvrkSimulationOptions o;
  const DvrkSeedSummary s = simulate_dvrk_seeds(o, 10);
  std::printf("%s", s.tables().c_str());
  const auto& tsai = s.methods.at("tsai");
  EXPECT_EQ(tsai.at("grasping_mean_mm").count, 10);
  // Its inputs: 10 poses of +-20 deg, kinematics 1 mm / 0.1 deg, a marker pose of
  // ~0.5 deg (0.3 px corners on a 40 mm marker, 10 frames). Field notes: ~0.19 deg
  // and ~13 mm with OpenCV's noise (0.002 rad / 5 mm camera). Before the fix
  // (the PSMs by eye-to-hand on a 20 mm tip marker) grasping was 22-68 mm.
  EXPECT_LT(tsai.at("ecm_handeye_rotation_deg").max, 1.5);
  EXPECT_LT(tsai.at("ecm_handeye_translation_mm").max, 10.0);
  EXPECT_LT(tsai.at("grasping_mean_mm").max, 10.0);  // every seed
  EXPECT_LT(tsai.at("grasping_mean_mm").mean, 6.0);
  EXPECT_LT(tsai.at("spiral_mean_mm").max, 12.0);
  // Table 3.2's ranking, on average over the seeds (as the corrected simulation shows).
  EXPECT_LT(s.methods.at("point").at("grasping_mean_mm").mean, tsai.at("grasping_mean_mm").mean);
  EXPECT_LT(s.methods.at("point").at("spiral_mean_mm").mean, tsai.at("spiral_mean_mm").mean);
  // The point method is stable across seeds (mean 0.78, spread 0.08 mm).
  EXPECT_LT(s.methods.at("point").at("grasping_mean_mm").max, 1.2);
}

TEST(FramesDvrkSimulation, BadOptionsAreClearErrors) {
  DvrkSimulationOptions o;
  o.board_dots = 2;
  EXPECT_THROW(simulate_dvrk(o), std::invalid_argument);
  o = {};
  o.tsai_poses = 2;
  EXPECT_THROW(simulate_dvrk(o), std::invalid_argument);
  o = {};
  o.depth_noise = -1;
  EXPECT_THROW(simulate_dvrk(o), std::invalid_argument);
  o = {};
  o.marker_views = 0;
  EXPECT_THROW(simulate_dvrk(o), std::invalid_argument);
  EXPECT_THROW(simulate_dvrk_seeds(DvrkSimulationOptions{}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::calibration
