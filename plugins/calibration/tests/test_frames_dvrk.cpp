// The dVRK simulation: deterministic, and the methods rank as in the thesis.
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
    EXPECT_GT(m.spiral.mean, 0.0);
  }
  // The point-based method beats Tsai at grasping (Table 3.2's ranking).
  EXPECT_LT(a.methods.at("point").grasping.mean, a.methods.at("tsai").grasping.mean);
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
}

}  // namespace
}  // namespace mspipe::calibration
