#include <gtest/gtest.h>

#include <vector>

#include "label_agreement.hpp"

namespace mspipe::registration {
namespace {

TEST(LabelAgreement, CountsPointsWhoseNearestVertexHasTheirLabel) {
  // A model: bladder (9) for x < 0, prostate (11) for x >= 0, vertices every 2 mm on a line.
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::uint16_t> vertex_labels;
  for (int i = -10; i <= 10; ++i) {
    vertices.emplace_back(0.002 * i, 0, 0);
    vertex_labels.push_back(i < 0 ? 9 : 11);
  }
  const std::vector<Eigen::Vector3d> points = {
      {-0.010, 0.001, 0},  // bladder, right
      {-0.004, 0, 0.001},  // labelled prostate over the bladder: wrong
      {0.006, 0, 0},       // prostate, right
      {0.0, 0.5, 0},       // far from the model: unmatched
  };
  const std::vector<std::uint16_t> labels = {9, 11, 11, 9};
  const LabelAgreement a = label_agreement(points, labels, vertices, vertex_labels);
  EXPECT_EQ(a.points, 4u);
  EXPECT_EQ(a.matched, 3u);
  EXPECT_EQ(a.agreeing, 2u);
  EXPECT_NEAR(a.agreement(), 2.0 / 3.0, 1e-12);
  EXPECT_EQ(a.per_label.at(11).matched, 2u);
  EXPECT_EQ(a.per_label.at(11).agreeing, 1u);
  EXPECT_EQ(a.per_label.at(9).matched, 1u);
}

TEST(LabelAgreement, BadInputIsRefusedWithTheSizes) {
  const std::vector<Eigen::Vector3d> p(2, Eigen::Vector3d::Zero());
  try {
    label_agreement(p, {1}, p, {1, 1});
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1 labels for 2 points"), std::string::npos) << e.what();
  }
  LabelAgreementOptions o;
  o.max_distance = 0;
  EXPECT_THROW(label_agreement(p, {1, 1}, p, {1, 1}, o), std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::registration
