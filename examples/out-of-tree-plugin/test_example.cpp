// The example plugin's tests, with mspipe's stage harness (mspipe::testing):
// the plugin as built is loaded into a registry, its stage run item by item,
// and its feature filter made from its declaration and tried on one image.
#include <gtest/gtest.h>

#include <mspipe/error.hpp>
#include <mspipe/payloads/scalar.hpp>
#include <mspipe/runtime/registry.hpp>
#include <mspipe/slam/feature_filter.hpp>
#include <mspipe/testing/stage_harness.hpp>

namespace {

const mspipe::Registry& plugin() {
  static mspipe::Registry* r = [] {
    auto* registry = new mspipe::Registry;
    registry->load_file(EXAMPLE_PLUGIN_FILE);
    return registry;
  }();
  return *r;
}

TEST(ExampleScale, MultipliesEachItemAndKeepsItsTimestamp) {
  auto h = mspipe::testing::StageHarness::from(plugin(), "example.scale");
  h.set("factor", 3.0);
  h.push("in", mspipe::Scalar{2.0}, 0.25);
  h.push("in", mspipe::Scalar{-1.5}, 0.5);
  h.finish();
  const auto out = h.outputs<mspipe::Scalar>("out");
  ASSERT_EQ(out.size(), 2u);
  EXPECT_DOUBLE_EQ(out[0]->value, 6.0);
  EXPECT_DOUBLE_EQ(out[1]->value, -4.5);
  EXPECT_DOUBLE_EQ(h.packets("out")[1].timestamp, 0.5);
}

TEST(ExampleScale, AFactorOutOfBoundsIsRefused) {
  auto h = mspipe::testing::StageHarness::from(plugin(), "example.scale");
  h.set("factor", 1e7);
  EXPECT_THROW(h.configure(), mspipe::ConfigError);
}

TEST(SpecularFilter, MarksFeaturesOnSaturatedPixelsOnly) {
  const mspipe::ExtensionSpec* spec = plugin().find_extension(mspipe::kFeatureFilterKind, "specular");
  ASSERT_NE(spec, nullptr);
  EXPECT_EQ(spec->interface_version, mspipe::kFeatureFilterInterfaceVersion);
  const auto* info = static_cast<const mspipe::FeatureFilterInfo*>(spec->details.get());
  ASSERT_TRUE(info->make);
  EXPECT_EQ(info->evidence, mspipe::FeatureEvidence::kSemantic);
  EXPECT_FALSE(info->reads_previous);

  mspipe::FeatureFilterInput in;
  in.grey = cv::Mat(48, 64, CV_8UC1, cv::Scalar(100));
  in.grey(cv::Rect(10, 10, 8, 8)).setTo(255);  // a highlight
  in.keypoints = {cv::KeyPoint(12, 12, 7), cv::KeyPoint(40, 30, 7), cv::KeyPoint(17, 17, 7)};
  in.resize_to_keypoints();
  mspipe::Params params(spec->params);
  auto filter = info->make(params);
  std::vector<std::uint8_t> dynamic(in.keypoints.size(), 0);
  filter->classify(in, dynamic);
  EXPECT_EQ(dynamic, (std::vector<std::uint8_t>{1, 0, 1}));
}

}  // namespace
