#include <gtest/gtest.h>

#include "peg_ring.hpp"
#include "synthetic_sequences.hpp"

namespace mspipe::segmentation {
namespace {

struct Errors {
  double ring_centre_mm = 0, ring_axis_deg = 0, peg_centre_mm = 0, peg_axis_deg = 0;
  int rings = 0, pegs = 0;
};

Errors compare(const testing::PegBoard& board, const std::vector<PegRingObject>& found) {
  Errors e;
  for (const testing::BoardObject& truth : board.objects) {
    const PegRingObject* match = nullptr;
    for (const PegRingObject& o : found) {
      if (o.colour == truth.colour && (o.kind == PegRingObject::Kind::kRing) == truth.ring) match = &o;
    }
    if (!match) continue;
    const double centre = 1000.0 * (match->centre - truth.centre).norm();
    const double axis = axis_angle_deg(match->axis, truth.axis);
    if (truth.ring) {
      e.ring_centre_mm = std::max(e.ring_centre_mm, centre);
      e.ring_axis_deg = std::max(e.ring_axis_deg, axis);
      ++e.rings;
    } else {
      e.peg_centre_mm = std::max(e.peg_centre_mm, centre);
      e.peg_axis_deg = std::max(e.peg_axis_deg, axis);
      ++e.pegs;
    }
  }
  return e;
}

// The thesis's Fig. 4.2 algorithm on a synthetic peg board with known poses
// and 0.5 mm depth noise: every ring and peg is found with its colour and
// kind, centres within a millimetre, axes within a few degrees (the torus fit
// removes the circle's bias of seeing only the near half of the tube).
TEST(PegRing, FindsRingsAndPegsWithKnownPoses) {
  for (std::uint64_t seed : {1, 2}) {
    const testing::PegBoard board = testing::peg_board(seed, 0.0005);
    const std::vector<PegRingObject> found = detect_pegs_rings(board.cloud, {}, true, true);
    const Errors e = compare(board, found);
    std::printf(
        "seed %d: %d rings (centre %.2f mm, axis %.2f deg), %d pegs (centre %.2f mm, axis %.2f deg), %zu found\n",
        static_cast<int>(seed), e.rings, e.ring_centre_mm, e.ring_axis_deg, e.pegs, e.peg_centre_mm, e.peg_axis_deg,
        found.size());
    EXPECT_EQ(found.size(), 8u);
    EXPECT_EQ(e.rings, 4);
    EXPECT_EQ(e.pegs, 4);
    EXPECT_LT(e.ring_centre_mm, 1.0);
    EXPECT_LT(e.ring_axis_deg, 3.0);
    EXPECT_LT(e.peg_centre_mm, 1.0);
    EXPECT_LT(e.peg_axis_deg, 2.0);
  }
}

TEST(PegRing, RingsOnlyAndColourSubsets) {
  const testing::PegBoard board = testing::peg_board(3, 0.0003);
  PegRingOptions o;
  o.colours = {default_peg_ring_colours()[3]};  // blue
  // Pegs once (the first frame), then rings only, skipping the known pegs.
  const auto pegs = detect_pegs_rings(board.cloud, o, false, true);
  ASSERT_EQ(pegs.size(), 1u);
  EXPECT_EQ(pegs[0].kind, PegRingObject::Kind::kPeg);
  EXPECT_NEAR(pegs[0].radius, 0.0025, 0.0003);
  const auto found = detect_pegs_rings(board.cloud, o, true, false, pegs);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].colour, "blue");
  EXPECT_EQ(found[0].kind, PegRingObject::Kind::kRing);
  EXPECT_NEAR(found[0].radius, 0.008, 0.0005);
  EXPECT_NEAR(found[0].tube_radius, 0.0015, 0.0005);
  EXPECT_TRUE(detect_pegs_rings(pcl::PointCloud<pcl::PointXYZRGB>(), {}, true, true).empty());
}

TEST(PegRing, OptionsAndAxisAngle) {
  PegRingOptions o;
  EXPECT_EQ(o.validate(), "");
  o.ring_radius_max_m = 0.001;
  EXPECT_NE(o.validate().find("ring_radius_max_m"), std::string::npos);
  o = {};
  o.colours.clear();
  EXPECT_NE(o.validate(), "");
  EXPECT_NEAR(axis_angle_deg({0, 0, 1}, {0, 0, -1}), 0.0, 1e-9);
  EXPECT_NEAR(axis_angle_deg({0, 0, 1}, {1, 0, 1}), 45.0, 1e-9);
  pcl::PointXYZRGB red;
  red.r = 200;
  red.g = 20;
  red.b = 30;
  EXPECT_TRUE(default_peg_ring_colours()[0].contains(red));
  EXPECT_FALSE(default_peg_ring_colours()[2].contains(red));
}

}  // namespace
}  // namespace mspipe::segmentation
